// microbenchmark: cost of the per-entry link loop with variable vs predictable trip counts
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>
#include <algorithm>
typedef double V8 __attribute__((vector_size(64)));
typedef double V4 __attribute__((vector_size(32)));
static const int cx[15]={0,1,-1,0,0,0,0,1,-1,1,-1,1,-1,-1,1};
static const int cy[15]={0,0,0,1,-1,0,0,1,-1,1,-1,-1,1,1,-1};
static const int cz[15]={0,0,0,0,0,1,-1,1,-1,-1,1,1,-1,1,-1};
struct LinkDir { double c[3], w6; };
struct LinkVec { V8 a; V4 b; };
LinkDir kDir[15]; LinkVec kVec[15];
long oo[15], oi[15];
struct Out { V8 Sa, Da, XSa, XDa, XXDa; V4 Db; };
__attribute__((noinline)) void run(double* f, const int* ex, const unsigned* em, long ne, Out& O) {
  V8 z8={0,0,0,0,0,0,0,0}; V4 z4={0,0,0,0};
  V8 Sa=z8,Da=z8,XSa=z8,XDa=z8,XXDa=z8; V4 Db=z4;
  const double Ux=0.001,Uy=0.002,Uz=-0.001,Gy=1e-4,Gz=2e-4;
  for (long e=0;e<ne;++e){
    const double dx = ex[e]&7;
    const double ux=Ux, uy=Uy+dx*Gy, uz=Uz+dx*Gz;
    const long n = ex[e];
    V8 sa=z8,da=z8; V4 db=z4;
    for (unsigned bits=em[e]; bits; bits&=bits-1){
      const int i=__builtin_ctz(bits);
      const LinkDir& L=kDir[i]; const LinkVec& K=kVec[i];
      const double a=f[n+oo[i]];
      const double fin=a-L.w6*(L.c[0]*ux+L.c[1]*uy+L.c[2]*uz);
      f[n+oi[i]]=fin;
      const double s_=a+fin, d=a-fin;
      sa+=s_*K.a; da+=d*K.a; db+=d*K.b;
    }
    Sa+=sa; XSa+=dx*sa; Da+=da; Db+=db; XDa+=dx*da; XXDa+=(dx*dx)*da;
  }
  O={Sa,Da,XSa,XDa,XXDa,Db};
}
int main(int argc,char**argv){
  const long cells=1<<14; // per population (128 KB each) -> 15 pops 1.9 MB
  for(int i=0;i<15;++i){double w=i==0?2./9:(i<7?1./9:1./72); kDir[i]={{double(cx[i]),double(cy[i]),double(cz[i])},6*w};
    kVec[i]={V8{double(cx[i]),double(cy[i]),double(cz[i]),1,double(cx[i]*cx[i]),double(cy[i]*cy[i]),double(cz[i]*cz[i]),double(cx[i]*cy[i])},V4{double(cx[i]*cz[i]),double(cy[i]*cz[i]),0,0}};
    oo[i]=long(i)*cells; oi[i]=long(i)*cells+ (cx[i]+32*cy[i]) + 15*cells; }
  std::vector<double> f(32*cells+1024,0.01);
  const long ne=200000;
  std::vector<int> ex(ne); std::vector<unsigned> em(ne);
  std::mt19937 rng(1);
  double P[8]={0,0.341,0.1431,0.145,0.1566,0.0971,0.0832,0.0342};
  std::discrete_distribution<int> pc(P,P+8);
  long n=64;
  for(long e=0;e<ne;++e){ n+=1+rng()%3; if(n>cells-64) n=64; ex[e]=n;
    int k=pc(rng); unsigned m=0; while(__builtin_popcount(m)<k) m|=1u<<(1+rng()%14); em[e]=m; }
  int mode=argc>1?atoi(argv[1]):0;
  if(mode==1){ // same masks, sorted by popcount (predictable trip count), positions unchanged
    std::stable_sort(em.begin(),em.end(),[](unsigned a,unsigned b){return __builtin_popcount(a)<__builtin_popcount(b);}); }
  if(mode==2){ // fixed popcount 3 -- compare per link
    for(long e=0;e<ne;++e){unsigned m=0; while(__builtin_popcount(m)<3) m|=1u<<(1+rng()%14); em[e]=m;} }
  long links=0; for(long e=0;e<ne;++e) links+=__builtin_popcount(em[e]);
  Out O; double best=1e9;
  for(int r=0;r<30;++r){ auto t0=std::chrono::steady_clock::now(); run(f.data(),ex.data(),em.data(),ne,O);
    double t=std::chrono::duration<double>(std::chrono::steady_clock::now()-t0).count(); best=std::min(best,t);}
  printf("mode %d: %.2f ns/entry, %.2f ns/link (links/entry %.2f) chk %g\n",mode,best/ne*1e9,best/links*1e9,double(links)/ne,O.Sa[0]+O.XXDa[3]);
}

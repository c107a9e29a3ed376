import numpy as np
rows=[l.split() for l in open('/work/shared/data/cmu/11_01.amc') if l.startswith('root ')]
y=np.array([float(r[6]) for r in rows])
def sm1(y): return np.abs(np.diff(y)).sum()
def sm2(y): return (np.abs(y[:-2]-2*y[1:-1]+y[2:])**2).sum()
def trail(y,n): return np.array([y[max(0,t-n+1):t+1].mean() for t in range(len(y))])
def cent(y,n):
    h=n//2; return np.array([y[max(0,t-h):t+h+1].mean() for t in range(len(y))])
for f,n in [(trail,2),(trail,3),(cent,3),(cent,5)]:
    z=f(y,n); print(f.__name__,n,"%.6f %.6f"%(sm1(z),sm2(z)))
# textbook kalman q=1e-4 default
for e in [0.005,0.01,0.02]:
    P=e; est=y[0]; out=[]
    for m in y:
        K=P/(P+e); est=est+K*(m-est); P=(1-K)*P+1e-4; out.append(est)
    z=np.array(out); print('kal',e,"%.6f %.6f"%(sm1(z),sm2(z)))

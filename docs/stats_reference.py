# The reference values of the tests in crates/sandbag/src/study/stats.rs, computed with the
# Python standard library alone (an independent t quantile by Simpson integration of the
# density, the exact bootstrap by enumerating every resample). Run: python3 docs/stats_reference.py
import math, statistics, itertools
def tpdf(x, df):
    return math.exp(math.lgamma((df+1)/2)-math.lgamma(df/2))/math.sqrt(df*math.pi)*(1+x*x/df)**(-(df+1)/2)
def tcdf(t, df, n=20000):
    # Simpson from 0 to t
    h=t/n; s=tpdf(0,df)+tpdf(t,df)
    for k in range(1,n): s+= (4 if k%2 else 2)*tpdf(k*h,df)
    return 0.5+s*h/3
def tq(p, df):
    lo,hi=0,100
    for _ in range(80):
        m=(lo+hi)/2
        if tcdf(m,df)<p: lo=m
        else: hi=m
    return (lo+hi)/2
print("t(0.975,4)", tq(0.975,4))
print("t(0.975,2)", tq(0.975,2))
v=[9.8,10.2,10.4,9.9,10.7]
print(statistics.mean(v), statistics.stdev(v))
def p7(v,p):
    v=sorted(v); h=(len(v)-1)*p; k=int(math.floor(h)); f=h-k
    return v[k]+f*(v[k+1]-v[k]) if k+1<len(v) else v[k]
print(p7([1,2,3,4,10],0.025), p7([1,2,3,4,10],0.975))
means=[sum(c)/5 for c in itertools.product([1,2,3,4,10],repeat=5)]
print("exact boot", p7(means,0.025), p7(means,0.975))
z=statistics.NormalDist().inv_cdf(0.975); print("z",z)
def wil(k,n):
    p=k/n; d=1+z*z/n; c=(p+z*z/(2*n))/d; h=z*math.sqrt(p*(1-p)/n+z*z/(4*n*n))/d
    return c-h,c+h
print(wil(3,3),wil(0,3),wil(5,10))

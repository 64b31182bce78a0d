"""Paper 002, Fig. 4 FOPI gain margin (printed 73.3 dB): the hypotheses tried. Exact FOPI for the
x/y rows of Table 4 on the Table 1 x, y and the implied x plant, and Oustaloup approximations
(eq. 6 and the 2N+1-pole variant of the paper's ref. [16]) for N = 4..6 on several bands. None gives
73.3 dB; quoted in docs/reproduction.md. Run: .venv/bin/python tests/python/reference/p002_fopi_gain_margin.py
"""
import numpy as np
ws=np.logspace(-3,6,900001); s=1j*ws
def f(Kp,Ki,K,T,al=0.7):
    L=(Kp+Ki*s**-al)*K/(s*(T*s+1)); ph=np.unwrap(np.angle(L)); i=np.where(np.diff(np.sign(ph+np.pi)))[0]
    j=np.argmin(abs(np.log(abs(L)))); pm=180+np.degrees(ph[j])
    return [round(20*np.log10(1/abs(L[k])),2) for k in i], round(pm,2), round(np.radians(pm)/ws[j],4)
rows={"x":(6.0389,11.9823),"y":(4.9848,9.7343)}
plants={"x1":(0.3075,0.1906),"y1":(0.3176,0.1066),"imp":(0.26819,0.1042)}
for r,(kp,ki) in rows.items():
    for p,(K,T) in plants.items(): print(r,p,f(kp,ki,K,T))

# --- approximated loops (implied x plant) ---
K,T=0.26819,0.10420; Kp,Ki,al=6.0389,11.9823,0.7
ws = np.logspace(-4, 7, 1100001); s = 1j * ws
def ora6(a,N,wl,wh):
    r=wh/wl; g=r**(a/N); e=r**((1-a)/N); mu=wl*np.sqrt(e); z=[];p=[]
    for n in range(N): z.append(mu); p.append(mu*g); mu=mu*g*e
    sh=lambda w: np.prod([(1+1j*w/zz)/(1+1j*w/pp) for zz,pp in zip(z,p)],axis=0)
    wc=np.sqrt(wl*wh); kf=wc**a/abs(sh(np.array([wc])))[0]
    return lambda w: kf*sh(w)
def chen(a,N,wl,wh):
    mu=wh/wl; k=np.arange(-N,N+1)
    wkp=wl*mu**((k+N+0.5-0.5*a)/(2*N+1)); wk=wl*mu**((k+N+0.5+0.5*a)/(2*N+1))
    return lambda w: wh**a*np.prod([(1j*w+z)/(1j*w+p) for z,p in zip(wkp,wk)],axis=0)
def gm(fr):
    L=(Kp+Ki*fr(ws))*K/(s*(T*s+1)); ph=np.unwrap(np.angle(L))
    i=np.where(np.diff(np.sign(ph+np.pi)))[0]
    j=np.argmin(abs(np.log(abs(L)))); pm=180+np.degrees(ph[j])
    return [(round(ws[k],1), round(20*np.log10(1/abs(L[k])),2)) for k in i], round(pm,2)
for name,f in (("eq6",ora6),("chen",chen)):
    for N in (4,5,6):
        for wl,wh in ((0.1,100),(0.01,100),(0.1,1000),(0.01,1000),(0.001,1000)):
            r=gm(f(-al,N,wl,wh))
            if r[0]: print(name,N,wl,wh,r)

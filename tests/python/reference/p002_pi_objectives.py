"""Paper 002, Table 3 y row: is the printed PI (K_p 31.45, K_i 28) optimal for either reading of
"IAE" under Table 2's limits?  Prints Q/Ms/Mp and both IAEs for the printed PI and for the PSO
result of `cosim design optimal-pi --plant crane-y` (load-step IAE), then a grid search for the
reference-step-IAE optimum. Quoted in docs/reproduction.md.
Run: .venv/bin/python tests/python/reference/p002_pi_objectives.py  (about 2 minutes)
"""
import numpy as np, control as ct
from scipy.optimize import minimize
G=ct.tf([0.3176],[0.1066,1,0]); t=np.linspace(0,30,300001); W=np.logspace(-3,4,70001)
def figs(kp,ki):
    C=ct.tf([kp,ki],[1,0]); L=C*G; S=1/(1+L(1j*W))
    ms=abs(S).max(); mp=abs(L(1j*W)*S).max(); q=abs(ki*G(1j*W)/(1j*W)*S).max()
    _,y=ct.step_response(ct.feedback(L,1),t); iae_r=np.trapezoid(abs(1-y),t)
    _,yd=ct.step_response(ct.feedback(G,C),t); iae_d=np.trapezoid(abs(yd),t)
    return dict(ms=ms,mp=mp,q=q,iae_ref=iae_r,iae_load=iae_d)
print("printed",figs(31.45,28)); print("ours",figs(25.01,34.99))
# grid search of reference-IAE optimum under constraints
best=None
for kp in np.linspace(15,45,61):
    for ki in np.linspace(10,45,71):
        C=ct.tf([kp,ki],[1,0]); L=C*G; S=1/(1+L(1j*W))
        ms=abs(S).max(); mp=abs(L(1j*W)*S).max(); q=abs(ki*G(1j*W)/(1j*W)*S).max()
        if q<=1.01 and 1.4<=ms<=1.6 and 1.2<=mp<=1.4:
            _,y=ct.step_response(ct.feedback(L,1),np.linspace(0,10,10001)); v=np.trapezoid(abs(1-y),np.linspace(0,10,10001))
            if best is None or v<best[0]: best=(v,kp,ki,ms,mp,q)
print("ref-IAE optimum on grid",best)

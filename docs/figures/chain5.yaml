# A chain of 5 unit masses between unit springs, a stop under mass 1 (docs/system-file.md)
name: five_dof chain
M: [[1,0,0,0,0],[0,1,0,0,0],[0,0,1,0,0],[0,0,0,1,0],[0,0,0,0,1]]
C: [[0.05,0,0,0,0],[0,0.05,0,0,0],[0,0,0.05,0,0],[0,0,0,0.05,0],[0,0,0,0,0.05]]
K: [[2,-1,0,0,0],[-1,2,-1,0,0],[0,-1,2,-1,0],[0,0,-1,2,-1],[0,0,0,-1,2]]
W: [[1],[0],[0],[0],[0]]
g_r: [0.1]
forcing: [{type: harmonic, amplitude: [1.5,0,0,0,0], omega: 1.2, phase: 0}]
impact_law: {type: poisson, restitution: [0.8]}
master: {q0: [0.2,0,0,0,0], u0: [0,0,0,0,0]}
slave: {q0: [0.1,0.05,0.05,0.05,0.05], u0: [0,0,0,0,0]}

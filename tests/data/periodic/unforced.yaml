# The impact oscillator without forcing: autonomous, no stroboscopic map (impactkit periodic
# refuses it; docs/errors.md).
name: unforced-oscillator
M: [[1]]
C: [[0.1]]
K: [[1]]
W: [[-1]]
g_r: [0.05]
impact_law: {type: newton, restitution: [0.8]}
master: {q0: [0], u0: [0]}

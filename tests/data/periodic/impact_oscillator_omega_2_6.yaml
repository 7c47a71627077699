# impactkit built-in example 'impact-oscillator' (docs/system-file.md)
name: impact-oscillator-2.6
M: [[1]]
C: [[0.1]]
K: [[1]]
W: [[-1]]
g_r: [0.05]
forcing: [{type: harmonic, amplitude: [1], omega: 2.6, phase: 0}]
impact_law: {type: newton, restitution: [0.8]}
master: {q0: [0], u0: [0]}
slave: {q0: [-0.2], u0: [0.3]}

name: bad
M: [["2", 0], [0, 2]]
C: [[0.04, -0.02], [-0.02, 0.02]]
K: [[2, -1], [-1, 1]]
W: [[1, 0], [0, 1]]
g_r: [-1.6, -1.5]
forcing: {type: harmonic, amplitude: [0, 5], omega: 3}
impact_law: {type: poisson, restitution: [0.8, 0.8]}
master: {q0: [1.6, 1.8], u0: [1, 1]}
slave: {q0: [1.6, 1.6], u0: [2, 1.3]}

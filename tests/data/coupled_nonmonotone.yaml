# Two strongly coupled contacts (G = W^T M^-1 W = [[1, 0.8], [0.8, 1]], normalised coupling 0.8)
# with very different Poisson coefficients: the impact map is not maximal monotone.
name: coupled-nonmonotone
M: [[1, 0], [0, 1]]
C: [[0.05, 0], [0, 0.05]]
K: [[1, 0], [0, 1]]
W: [[1, 0.8], [0, 0.6]]
g_r: [0, 0]
impact_law: {type: poisson, restitution: [0.9, 0.1]}
master: {q0: [0.5, 0.5], u0: [-1, 0]}
slave: {q0: [0, 0], u0: [0, 0]}

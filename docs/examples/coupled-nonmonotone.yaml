# The counter-case of the remark after Definition 3 (docs/system-file.md for the format): a unit
# point mass in the plane, held by unit springs in both directions, between two walls whose normals
# n1 = (1, 0) and n2 = (0.8, 0.6) are 36.9 degrees apart (a wedge corner at distance 0.2 from the
# rest position). The contacts are strongly coupled, G = W^T M^-1 W = [[1, 0.8], [0.8, 1]], and
# their Poisson coefficients very different (0.9 and 0.1): the impact map is NOT maximal monotone
# (impactkit certify: L_S = 1.398 > 1), so Theorem 1's assumption (A3) fails. With equal
# coefficients (certify --restitution e,e) the same system is monotone.
# Used by scripts/reproduce-paper for the counter-case and the (eps1, eps2) map.
name: coupled-nonmonotone
M: [[1, 0], [0, 1]]
C: [[0.05, 0], [0, 0.05]]
K: [[1, 0], [0, 1]]
W: [[1, 0.8], [0, 0.6]]
g_r: [0.2, 0.2]
forcing: [{type: harmonic, amplitude: [-0.6, -0.5], omega: 1.3, phase: 0}]
impact_law: {type: poisson, restitution: [0.9, 0.1]}
master: {q0: [0.5, 0.5], u0: [-1, 0]}
slave: {q0: [0, 0], u0: [0, 0]}

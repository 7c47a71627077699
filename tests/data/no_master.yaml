# A system without a master initial state (a measured log must drive it): two masses at two
# stops, the slave alone.
name: no-master
M: [[1, 0], [0, 1]]
C: [[0.05, 0], [0, 0.05]]
K: [[1, 0], [0, 1]]
W: [[1, 0], [0, 1]]
g_r: [0.5, 0.5]
impact_law: {type: newton, restitution: [0.8, 0.8]}
forcing: {type: harmonic, amplitude: [1.0, 0.0], omega: 1.2}
slave: {q0: [0, 0], u0: [0, 0]}

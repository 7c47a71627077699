# impactkit built-in example 'beam' (docs/system-file.md)
name: beam
M: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
C: [[0.085, 0, 0], [0, 0.085, 0], [0, 0, 0.085]]
K: [[12.3623633683262, 0, 0], [0, 485.51881851337083, 0], [0, 0, 3806.5462663914477]]
W: [[1.6360192840029317], [-0.7456273474197523], [-0]]
g_r: [0]
forcing: [{type: harmonic, amplitude: [-2.119950179477286, -1.1748814360122724, -0.6888564912649815], omega: 9.5, phase: 0}]
gap_offset: [{type: harmonic, amplitude: [-0.03], omega: 9.5, phase: 0}]
impact_law: {type: poisson, restitution: [0.7]}
master: {q0: [0.05, 0, 0], u0: [0, 0, 0]}
slave: {q0: [-0.14, -0.023, -0.0081], u0: [0, 0, 0]}

# The impact oscillator (omega = 2.5) with the stop at g_r = R (1 + 1e-9), R the amplitude of the
# forced response without impacts (R = F / sqrt((k - m w^2)^2 + (c w)^2)): that response touches
# the stop with zero velocity, a grazing orbit (impactkit periodic refuses it; docs/errors.md,
# tests/analysis/test_periodic_orbit.cpp). Its state at t = 0: (A, w B) =
# (-0.19004524886877827, 0.022624434389140274).
name: grazing-oscillator
M: [[1]]
C: [[0.1]]
K: [[1]]
W: [[-1]]
g_r: [0.19026059785205823]
forcing: [{type: harmonic, amplitude: [1], omega: 2.5, phase: 0}]
impact_law: {type: newton, restitution: [0.8]}
master: {q0: [-0.19004524886877827], u0: [0.022624434389140274]}

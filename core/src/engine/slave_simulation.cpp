// simulateObserver and simulateSlave are defined with the engine (hybrid_engine.cpp).
#include "impactkit/core/engine/slave_simulation.hpp"

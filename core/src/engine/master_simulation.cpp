// simulateMaster and automaticMaxStep are defined with the engine (hybrid_engine.cpp); this
// translation unit keeps the public header's one-to-one source file.
#include "impactkit/core/engine/master_simulation.hpp"

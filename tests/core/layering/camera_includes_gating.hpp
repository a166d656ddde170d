// An upward include: the camera stage may not know the gate.
#include "core/gating/gate.hpp"

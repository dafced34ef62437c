#include "arcnav/primitives/trajectory.h"

// Everything of the qdmp core (Eigen only) in one include.
#pragma once

#include "qdmp/basis.hpp"
#include "qdmp/cartesian_dmp.hpp"
#include "qdmp/demo.hpp"
#include "qdmp/errors.hpp"
#include "qdmp/finite_difference.hpp"
#include "qdmp/modulation.hpp"
#include "qdmp/options.hpp"
#include "qdmp/orientation_dmp.hpp"
#include "qdmp/phase.hpp"
#include "qdmp/position_dmp.hpp"
#include "qdmp/quaternion.hpp"
#include "qdmp/sim.hpp"

// Everything of the qdmp core (Eigen and nlohmann-json only) in one include,
// layer by layer: the basics, the Lie-group maths (lie/), the DMP systems and
// their runner (dmp/), the model file (io/). The robot part is qdmp/robot/.
#pragma once

#include "qdmp/errors.hpp"
#include "qdmp/limits.hpp"
#include "qdmp/ownership.hpp"
#include "qdmp/types.hpp"
#include "qdmp/version.hpp"

#include "qdmp/lie/finite_difference.hpp"
#include "qdmp/lie/quaternion.hpp"

#include "qdmp/dmp/basis.hpp"
#include "qdmp/dmp/cartesian_dmp.hpp"
#include "qdmp/dmp/demo_samples.hpp"
#include "qdmp/dmp/dmp.hpp"
#include "qdmp/dmp/integrator.hpp"
#include "qdmp/dmp/modulation.hpp"
#include "qdmp/dmp/options.hpp"
#include "qdmp/dmp/orientation_dmp.hpp"
#include "qdmp/dmp/phase.hpp"
#include "qdmp/dmp/period.hpp"
#include "qdmp/dmp/periodic_basis.hpp"
#include "qdmp/dmp/position_dmp.hpp"
#include "qdmp/dmp/rhythmic_dmp.hpp"
#include "qdmp/dmp/ude_stability.hpp"

#include "qdmp/io/model_json.hpp"

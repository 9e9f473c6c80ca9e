// Everything a user of the library may call.
#pragma once

#include "hyservo/batch.hpp"
#include "hyservo/bound.hpp"
#include "hyservo/claims.hpp"
#include "hyservo/controller.hpp"
#include "hyservo/disturbance.hpp"
#include "hyservo/montecarlo.hpp"
#include "hyservo/output.hpp"
#include "hyservo/parameters.hpp"
#include "hyservo/plant.hpp"
#include "hyservo/scenario.hpp"
#include "hyservo/simulator.hpp"
#include "hyservo/theory.hpp"
#include "hyservo/trajectory.hpp"
#include "hyservo/tune.hpp"
#include "hyservo/version.hpp"

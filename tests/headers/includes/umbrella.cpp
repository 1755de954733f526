// SPDX-License-Identifier: MIT
#include <poise/poise.hpp>

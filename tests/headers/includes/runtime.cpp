// SPDX-License-Identifier: MIT
#include <poise/runtime.hpp>

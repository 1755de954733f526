#include <poise/runtime.hpp>

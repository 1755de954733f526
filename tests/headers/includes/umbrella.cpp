#include <poise/poise.hpp>

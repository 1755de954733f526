// SPDX-License-Identifier: MIT
// Every member of the float controller and of the components it is built from, compiled
// with the MCU flags (-Wdouble-promotion -Werror -fno-exceptions -fno-rtti): main.cpp only
// instantiates what the tick and the default construction use, these explicit
// instantiations also cover the other members (paper(), the accessors, the optional
// branches' helpers). Nothing here is called, so --gc-sections drops the code again and the
// ELF's size is that of main.cpp's program.

#include <poise/control/lateral_stepping_controller.hpp>

namespace poise {

template class LateralSteppingController<float>;
template struct LateralSteppingConfig<float>;
template class ClosedChain<float>;
template class SingleSupportKinematics<float>;
template class IntegralCopLaw<float>;
template class StaticMap<float>;
template class PhaseMachine<float>;
template class CopEstimator<float, DoubleSupportEdges>;
template class TorqueAllocator<float, MinimumNormInverse, LoadAwareSplit<float>>;
template struct SidewaysForceModel<float>;
template struct LoadAwareSplit<float>;
template struct CopThresholdGuard<float>;
template struct DebouncedTouchdownGuard<float>;
template struct DefaultSafetyGuard<float>;
template struct SmoothRamp<float>;
template struct LiftProfile<float>;
template struct UpHoldDown<float>;

}  // namespace poise

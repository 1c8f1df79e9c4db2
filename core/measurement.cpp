#include "core/measurement.h"

namespace rolab {
std::string_view toString(SensorKind k) {
  switch (k) {
    case SensorKind::kUwb: return "uwb";
    case SensorKind::kSonar: return "sonar";
  }
  return "unknown";
}
}  // namespace rolab

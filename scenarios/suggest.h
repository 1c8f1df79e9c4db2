#pragma once
/// @file suggest.h
/// @brief The scenario loader's names for core/suggest.h (the project's one edit distance), kept so
/// the loader's sources read as before.
#include "core/suggest.h"

namespace rolab::scenarios::detail {
using rolab::closestMatch;
using rolab::editDistance;
using rolab::unknownKeyMessage;
using rolab::unknownMessage;
}  // namespace rolab::scenarios::detail

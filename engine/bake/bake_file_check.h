#pragma once
// The consistency check of a bake, which both the bake file's writing and its reading apply
// (private to engine/bake), and the names its messages use.
#include <string>

#include "engine/bake/bake.h"

namespace bounce::bake::detail {

// The problem with a bake ("" if none): everything the GI passes index or multiply must be in
// range and finite. Only the matrix the compression calls for is checked (and must exist);
// otherMatrixEmpty: the other one must be empty too (as a file stores it).
std::string checkBake(const Bake& b, bool otherMatrixEmpty);

std::string floatText(double v);  // "%.9g"
// Kept here rather than calling compressionName() so the file format has no link-time
// dependency on the stages (and its names cannot drift with theirs).
const char* compressionText(Compression c);

}  // namespace bounce::bake::detail

#pragma once
// Repair of a tree edge that failed its (lazy) certification: the edge a -> b is split at its
// midpoint, the midpoint is retracted into the delta-free space (the extender's retraction,
// moving orthogonally to the edge), and each half is certified or split again. Both ends are
// valid nodes; typically the straight chart line between two contact poses cuts a corner that
// the extension's steps went around.
#include <vector>

#include "planner/search/contact_extender.h"

namespace cmg {

/// Appends to `inserted` the configurations (in path order, a and b excluded) that turn a -> b
/// into a chain of certified edges, splitting at most `depth` times along any branch (at most
/// 2^depth - 1 inserts). Returns false, with `inserted` restored, when some half still fails at
/// that depth or a midpoint cannot be retracted. Uses the extender's StateValidity and frame.
bool repair_edge(const ContactExtender& extender, const Config& a, const Config& b, int depth,
                 std::vector<Config>& inserted, ExtendWorkspace& ws, ExtendStats& stats);

}  // namespace cmg

#pragma once
// Names the calling thread for the operating system, so that top -H, perf and a debugger show
// which of the estimator's threads is which (Linux keeps 15 characters; elsewhere a no-op).
#include <string>

namespace lviq {

void nameThisThread(const std::string& name);
/// The calling thread's name as the operating system holds it ("" where unsupported).
std::string thisThreadName();

}  // namespace lviq

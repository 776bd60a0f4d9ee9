#include "lviq/threading/thread_name.hpp"

#if defined(__linux__)
#include <pthread.h>
#endif

namespace lviq {

void nameThisThread(const std::string& name) {
#if defined(__linux__)
  pthread_setname_np(pthread_self(), name.substr(0, 15).c_str());
#else
  (void)name;
#endif
}

std::string thisThreadName() {
#if defined(__linux__)
  char buf[16] = {};
  if (pthread_getname_np(pthread_self(), buf, sizeof buf) == 0) return buf;
#endif
  return "";
}

}  // namespace lviq

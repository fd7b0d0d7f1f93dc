#include <cstdarg>
#include <cstdio>
#include <mutex>
#include <stdexcept>

#include "simcore/ode_raii.hpp"
#include "simcore/types.hpp"

namespace simcore {
namespace {

thread_local std::vector<std::string> t_messages;
thread_local bool t_thread_ready = false;

std::string format(int num, const char* msg, va_list ap) {
  char buf[1024];
  std::vsnprintf(buf, sizeof(buf), msg, ap);
  return "ODE " + std::to_string(num) + ": " + buf;
}

void on_error(int num, const char* msg, va_list ap) { throw OdeError(format(num, msg, ap)); }
void on_debug(int num, const char* msg, va_list ap) { throw OdeError(format(num, msg, ap)); }
void on_message(int num, const char* msg, va_list ap) {
  if (t_messages.size() < 64) t_messages.push_back(format(num, msg, ap));
}

}  // namespace

void OdeRuntime::ensure_initialised() {
  static std::once_flag once;
  std::call_once(once, [] {
    dInitODE2(0);
    dSetErrorHandler(&on_error);
    dSetDebugHandler(&on_debug);
    dSetMessageHandler(&on_message);
  });
}

void OdeRuntime::ensure_thread() {
  ensure_initialised();
  if (!t_thread_ready) {
    if (!dAllocateODEDataForThread(dAllocateMaskAll)) throw OdeError("dAllocateODEDataForThread failed");
    t_thread_ready = true;
  }
}

std::vector<std::string> OdeRuntime::take_messages() {
  std::vector<std::string> out;
  out.swap(t_messages);
  return out;
}

const char* status_name(Status s) {
  switch (s) {
    case Status::OK: return "OK";
    case Status::NO_HANDLE_CONTACT: return "NO_HANDLE_CONTACT";
    case Status::UNSTABLE: return "UNSTABLE";
    case Status::STAGE1_TIMEOUT: return "STAGE1_TIMEOUT";
    case Status::STAGE2_TIMEOUT: return "STAGE2_TIMEOUT";
    case Status::TORQUE_LIMIT: return "TORQUE_LIMIT";
  }
  return "UNKNOWN";
}

}  // namespace simcore

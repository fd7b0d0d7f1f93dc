// RAII owners for the ODE handles of one evaluation, and the process-wide ODE runtime.
#pragma once

#include <ode/ode.h>
#include <ode/threading_impl.h>

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace simcore {

struct WorldDeleter {
  void operator()(dxWorld* w) const { dWorldDestroy(w); }
};
struct SpaceDeleter {
  void operator()(dxSpace* s) const { dSpaceDestroy(s); }  // also destroys its geoms
};
struct JointGroupDeleter {
  void operator()(dxJointGroup* g) const { dJointGroupDestroy(g); }
};

struct ThreadingDeleter {
  void operator()(dxThreadingImplementation* t) const { dThreadingFreeImplementation(t); }
};

using ThreadingPtr = std::unique_ptr<dxThreadingImplementation, ThreadingDeleter>;
using WorldPtr = std::unique_ptr<dxWorld, WorldDeleter>;
using SpacePtr = std::unique_ptr<dxSpace, SpaceDeleter>;
using JointGroupPtr = std::unique_ptr<dxJointGroup, JointGroupDeleter>;

// Process-wide ODE set-up: dInitODE2 once, error/debug/message handlers that throw
// (errors, debug assertions) or record (messages) instead of aborting the process.
class OdeRuntime {
 public:
  static void ensure_initialised();
  // Must be called by every thread before it runs an evaluation (idempotent per thread).
  static void ensure_thread();
  // Messages ODE printed on this thread since the last call (cleared on read).
  static std::vector<std::string> take_messages();
};

// An ODE error raised through the error/debug handler.
struct OdeError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Owns world, space and the per-step contact group of one evaluation, and the world's own
// (self-threaded) stepping implementation, so that no stepper state is shared between evaluations
// running on different threads. Members are destroyed in reverse order: space (geoms), contacts,
// world, then the threading implementation.
struct OdeScene {
  ThreadingPtr threading;
  WorldPtr world;
  JointGroupPtr contacts;
  SpacePtr space;
  OdeScene()
      : threading(dThreadingAllocateSelfThreadedImplementation()),
        world(dWorldCreate()),
        contacts(dJointGroupCreate(0)),
        space(dSimpleSpaceCreate(nullptr)) {
    dWorldSetStepThreadingImplementation(world.get(), dThreadingImplementationGetFunctions(threading.get()),
                                         threading.get());
    dWorldSetStepIslandsProcessingMaxThreadCount(world.get(), 1);
  }
  ~OdeScene() {
    space.reset();
    contacts.reset();
    dWorldSetStepThreadingImplementation(world.get(), nullptr, nullptr);
    world.reset();
    threading.reset();
  }
  OdeScene(const OdeScene&) = delete;
  OdeScene& operator=(const OdeScene&) = delete;
};

}  // namespace simcore

// Small vector maths on Vec3 / Quat, and the conversions to and from ODE's arrays and body frames.
#pragma once

#include <ode/ode.h>

#include <array>
#include <cmath>

#include "simcore/types.hpp"

namespace simcore {

// ROS (x,y,z,w) <-> ODE (w,x,y,z)
inline void to_ode(const Quat& q, dQuaternion out) {
  out[0] = q[3];
  out[1] = q[0];
  out[2] = q[1];
  out[3] = q[2];
}
inline Quat from_ode(const dReal* q) { return {q[1], q[2], q[3], q[0]}; }

inline Vec3 v3(const dReal* p) { return {p[0], p[1], p[2]}; }

inline Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline Vec3 add(const Vec3& a, const Vec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
inline Vec3 scale(const Vec3& a, double k) { return {a[0] * k, a[1] * k, a[2] * k}; }
inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }
inline double angle_between(const Vec3& a, const Vec3& b) { return std::atan2(norm(cross(a, b)), dot(a, b)); }
inline bool finite3(const dReal* p) { return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]); }

inline Vec3 mat_vec(const dMatrix3 R, const Vec3& v) {
  dVector3 in{v[0], v[1], v[2], 0}, out;
  dMultiply0_331(out, R, in);
  return v3(out);
}

inline Vec3 rotate(const Quat& q, const Vec3& v) {
  dQuaternion oq;
  to_ode(q, oq);
  dMatrix3 R;
  dRfromQ(R, oq);
  return mat_vec(R, v);
}

inline Quat qmul(const Quat& a, const Quat& b) {
  dQuaternion oa, ob, oc;
  to_ode(a, oa);
  to_ode(b, ob);
  dQMultiply0(oc, oa, ob);
  return from_ode(oc);
}

// The smallest rotation (ODE rotation matrix) that turns unit vector a onto unit vector b.
inline void rotation_between(const Vec3& a, const Vec3& b, dMatrix3 R) {
  Vec3 c = cross(a, b);
  double s = norm(c);
  double angle = std::atan2(s, dot(a, b));
  if (s < 1e-15) {
    dRSetIdentity(R);
    return;
  }
  dRFromAxisAndAngle(R, c[0], c[1], c[2], angle);
}

// a body's point / direction between its frame (local) and the world frame, through ODE's own
// conversions (they share one signature)
using BodyFrameMap = void (*)(dBodyID, dReal, dReal, dReal, dVector3);
inline Vec3 body_frame_map(BodyFrameMap map, dBodyID b, const Vec3& v) {
  dVector3 out;
  map(b, v[0], v[1], v[2], out);
  return v3(out);
}
inline Vec3 body_point(dBodyID b, const Vec3& local) { return body_frame_map(dBodyGetRelPointPos, b, local); }
inline Vec3 body_vector(dBodyID b, const Vec3& local) { return body_frame_map(dBodyVectorToWorld, b, local); }
inline Vec3 local_point(dBodyID b, const Vec3& world) { return body_frame_map(dBodyGetPosRelPoint, b, world); }
inline Vec3 local_vector(dBodyID b, const Vec3& world) { return body_frame_map(dBodyVectorFromWorld, b, world); }

}  // namespace simcore

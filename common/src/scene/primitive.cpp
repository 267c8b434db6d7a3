#include "scene/primitive.hpp"

namespace roomcast::scene {

PreparedPrimitive prepare(const Primitive& p, const cv::Vec3d& o) {
  PreparedPrimitive q;
  q.prim = &p;
  if (!p.capsule) {
    cv::Matx33d m;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) m(r, c) = p.axes(c, r) / p.semi[r];
    q.m = cv::Matx33f(m);
    const cv::Vec3d ol = m * (o - p.centre);
    q.o_local = cv::Vec3f(ol);
    q.c_term = static_cast<float>(ol.dot(ol) - 1.0);
    cv::Matx33d n;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) n(r, c) = p.axes(r, c) / p.semi[c];
    q.normal = cv::Matx33f(n);
  } else {
    const cv::Vec3d ba = p.b - p.a, oa = o - p.a;
    q.ba = cv::Vec3f(ba);
    q.oa = cv::Vec3f(oa);
    q.baba = static_cast<float>(ba.dot(ba));
    q.baoa = static_cast<float>(ba.dot(oa));
    q.oaoa_rr = static_cast<float>(oa.dot(oa) - p.radius * p.radius);
    const cv::Vec3d ob = o - p.b;
    q.obob_rr = static_cast<float>(ob.dot(ob) - p.radius * p.radius);
  }
  return q;
}

}  // namespace roomcast::scene

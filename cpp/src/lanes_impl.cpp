// One RK4 step of W closed loops in lockstep, one per SIMD lane (docs/throughput.md): the
// scalar loop's own step (loop_kernel.hpp) on a pack of W doubles. Built once per instruction
// set with HEXAPILOT_LANE_WIDTH = 2 (SSE2), 4 (AVX2+FMA) or 8 (AVX-512) and -fno-math-errno;
// the driver (lanes.cpp) picks one at run time. This file only moves the lanes' state between
// the driver's block and packs, and hands the pilot to the driver.
#include "lanes_internal.hpp"
#include "loop_kernel.hpp"

#ifndef HEXAPILOT_LANE_WIDTH
#error "HEXAPILOT_LANE_WIDTH must be set"
#endif
#define HEXAPILOT_CAT2(a, b) a##b
#define HEXAPILOT_CAT(a, b) HEXAPILOT_CAT2(a, b)
#define HEXAPILOT_STEP HEXAPILOT_CAT(step_w, HEXAPILOT_LANE_WIDTH)

namespace hexapilot {
namespace detail {
namespace {

inline Pack load(const double* x) {
  Pack p;
#pragma GCC unroll 8
  for (int i = 0; i < kW; ++i) p[i] = x[i];
  return p;
}
inline void store(const Pack& p, double* x) {
#pragma GCC unroll 8
  for (int i = 0; i < kW; ++i) x[i] = p[i];
}

// The step's host on packs: the pilot lane by lane through the driver, the force Mbar a + hbar
// (the lanes hold CTC and NCT, no augmentation).
struct PackHost {
  LaneHost& driver;

  template <class F>
  void per_lane(const Pack (&e)[6], const Pack (&ed)[6], const Mask& running, Pack (&y)[6], Pack (&yd)[6],
                F&& pilot) {
    for (int i = 0; i < 6; ++i) y[i] = e[i], yd[i] = ed[i];
    for (int l = 0; l < kW; ++l) {
      if (!running[l]) continue;
      double el[6], edl[6], yl[6], ydl[6];
      for (int i = 0; i < 6; ++i) el[i] = e[i][l], edl[i] = ed[i][l];
      pilot(l, el, edl, yl, ydl);
      for (int i = 0; i < 6; ++i) y[i][l] = yl[i], yd[i][l] = ydl[i];
    }
  }
  void pilot_at_sample(const Pack (&e)[6], const Pack (&ed)[6], const Mask& running, Pack (&y)[6],
                       Pack (&yd)[6]) {
    per_lane(e, ed, running, y, yd, [&](int l, auto& el, auto& edl, auto& yl, auto& ydl) {
      driver.pilot_sample(l, el, edl, yl, ydl);
    });
  }
  void pilot_at_stage(double c, const Pack (&e)[6], const Pack (&ed)[6], const Mask& running, Pack (&y)[6],
                      Pack (&yd)[6]) {
    per_lane(e, ed, running, y, yd, [&](int l, auto& el, auto& edl, auto& yl, auto& ydl) {
      driver.pilot_stage(l, c, el, edl, yl, ydl);
    });
  }
  void force(const ModelT<Pack>& d, const Pack (&)[6], const Pack (&)[6], const Pack (&)[6],
             const Pack (&a)[6], bool, Pack (&f)[6]) {
    model_force(d, a, f);
  }
};

}  // namespace

void HEXAPILOT_STEP(const Mechanism& plant, const Mechanism& model, const StepSettings& s, LaneBlock& b,
                    LaneHost& host) {
  StatusT<Pack> st;
  Mask last;
  for (int l = 0; l < kW; ++l) {
    st.code[l] = b.active[l] ? kOk : kIdle, st.stage[l] = 0;
    last[l] = b.last[l] ? -1 : 0;
  }
  LoopStateT<Pack> x;
  GainsT<Pack> g;
  ReferenceT<Pack> ref;
  for (int i = 0; i < 6; ++i) {
    x.u[i] = load(b.u[i]), x.v[i] = load(b.v[i]);
    x.torque_squared[i] = load(b.torque_squared[i]), x.max_error[i] = load(b.max_error[i]);
    x.e2_sum[i] = load(b.e2_sum[i]);
    g.kv[i] = load(b.kv[i]), g.kp[i] = load(b.kp[i]);
    for (int w = 0; w < 3; ++w) {
      ref.at[w].u[i] = load(b.des[w][0][i]);
      ref.at[w].u_dot[i] = load(b.des[w][1][i]);
      ref.at[w].u_ddot[i] = load(b.des[w][2][i]);
    }
  }
  x.cost = load(b.cost);
  g.alpha1 = load(b.alpha1), g.alpha2 = load(b.alpha2), g.delta1 = load(b.delta1), g.delta2 = load(b.delta2);

  PackHost ph{host};
  SampleT<Pack> out{};  // zero where no lane reaches the sample
  closed_loop_step(plant, model, s, g, ref, last, ph, x, st, out);

  for (int i = 0; i < 6; ++i) {
    store(x.u[i], b.u[i]), store(x.v[i], b.v[i]);
    store(x.torque_squared[i], b.torque_squared[i]), store(x.max_error[i], b.max_error[i]);
    store(x.e2_sum[i], b.e2_sum[i]);
  }
  store(x.cost, b.cost);
  for (int i = 0; i < 6; ++i) store(out.u_ddot[i], b.u_ddot[i]), store(out.tau[i], b.tau[i]);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) store(out.R[i][j], b.R[3 * i + j]), store(out.E[i][j], b.E[3 * i + j]);
  for (int l = 0; l < kW; ++l)
    b.status[l] = st.code[l], b.fail_stage[l] = st.stage[l], b.sampled[l] = st.sampled[l];
}

}  // namespace detail
}  // namespace hexapilot

#include "stack/tracking_trace.hpp"

#include <cstdio>
#include <stdexcept>

namespace quadpips::app {

TrackingTrace::TrackingTrace(std::size_t capacity) : samples_(capacity) {}

void TrackingTrace::record(const TrackingSample& s) noexcept {
  if (size_ >= samples_.size()) {
    ++dropped_;
    return;
  }
  samples_[size_++] = s;
}

void TrackingTrace::write_csv(const std::string& path) const {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) throw std::runtime_error(path + ": cannot write the tracking trace");
  std::fprintf(f, "t,x,y,z,roll,pitch,yaw,on_reference,ref_x,ref_y,ref_z,err_x,err_y,err_z,contact_lf,contact_rf,contact_lh,contact_rh,violation,plan_x,plan_y,plan_z,ref_ahead_x,ref_ahead_y,ref_ahead_z,fz_lf,fz_rf,fz_lh,fz_rh,com_x,com_y,com_z");
  for (const char* leg : {"lf", "rf", "lh", "rh"}) std::fprintf(f, ",foot_%s_x,foot_%s_y,foot_%s_z", leg, leg, leg);
  std::fprintf(f, ",com_full_x,com_full_y,com_full_z,ref_com_x,ref_com_y,ref_com_z,ref_vcom_x,ref_vcom_y,ref_vcom_z,step");
  for (const char* leg : {"lf", "rf", "lh", "rh"}) std::fprintf(f, ",ref_foot_%s_x,ref_foot_%s_y,ref_foot_%s_z", leg, leg, leg);
  for (const char* leg : {"lf", "rf", "lh", "rh"}) std::fprintf(f, ",tau_%s_haa,tau_%s_hfe,tau_%s_kfe", leg, leg, leg);
  for (const char* leg : {"lf", "rf", "lh", "rh"}) std::fprintf(f, ",dq_%s_haa,dq_%s_hfe,dq_%s_kfe", leg, leg, leg);
  for (const char* leg : {"lf", "rf", "lh", "rh"}) std::fprintf(f, ",mpc_dq_%s_haa,mpc_dq_%s_hfe,mpc_dq_%s_kfe", leg, leg, leg);
  for (const char* leg : {"lf", "rf", "lh", "rh"}) std::fprintf(f, ",ref_dq_%s_haa,ref_dq_%s_hfe,ref_dq_%s_kfe", leg, leg, leg);
  for (const char* leg : {"lf", "rf", "lh", "rh"}) std::fprintf(f, ",q_%s_haa,q_%s_hfe,q_%s_kfe", leg, leg, leg);
  for (const char* leg : {"lf", "rf", "lh", "rh"}) std::fprintf(f, ",ref_q_%s_haa,ref_q_%s_hfe,ref_q_%s_kfe", leg, leg, leg);
  std::fprintf(f, "\n");
  for (std::size_t i = 0; i < size_; ++i) {
    const TrackingSample& s = samples_[i];
    const bool r = s.on_reference;
    std::fprintf(f, "%.3f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%d,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%d,%d,%d,%d,%.4g,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.1f,%.1f,%.1f,%.1f,%.4f,%.4f,%.4f", s.t, s.base[0], s.base[1],
                 s.base[2], s.rpy[0], s.rpy[1], s.rpy[2], r ? 1 : 0, s.reference[0], s.reference[1], s.reference[2],
                 r ? s.base[0] - s.reference[0] : 0.0, r ? s.base[1] - s.reference[1] : 0.0, r ? s.base[2] - s.reference[2] : 0.0,
                 s.contact[0] ? 1 : 0, s.contact[1] ? 1 : 0, s.contact[2] ? 1 : 0, s.contact[3] ? 1 : 0, s.violation,
                 s.plan_ahead[0], s.plan_ahead[1], s.plan_ahead[2], s.reference_ahead[0], s.reference_ahead[1],
                 s.reference_ahead[2], s.force_z[0], s.force_z[1], s.force_z[2], s.force_z[3], s.com[0], s.com[1], s.com[2]);
    for (const auto& p : s.feet) std::fprintf(f, ",%.4f,%.4f,%.4f", p[0], p[1], p[2]);
    std::fprintf(f, ",%.4f,%.4f,%.4f,%.4f,%.4f,%.4f", s.com_full[0], s.com_full[1], s.com_full[2], s.reference_com[0],
                 s.reference_com[1], s.reference_com[2]);
    std::fprintf(f, ",%.4f,%.4f,%.4f,%.4g", s.reference_vcom[0], s.reference_vcom[1], s.reference_vcom[2], s.step);
    for (const auto& p : s.reference_feet) std::fprintf(f, ",%.4f,%.4f,%.4f", p[0], p[1], p[2]);
    for (const double t : s.tau) std::fprintf(f, ",%.2f", t);
    for (const double v : s.dq) std::fprintf(f, ",%.3f", v);
    for (const double v : s.mpc_dq) std::fprintf(f, ",%.3f", v);
    for (const double v : s.reference_dq) std::fprintf(f, ",%.3f", v);
    for (const double v : s.q) std::fprintf(f, ",%.4f", v);
    for (const double v : s.reference_q) std::fprintf(f, ",%.4f", v);
    std::fprintf(f, "\n");
  }
  const bool failed = std::ferror(f) != 0;
  if (std::fclose(f) != 0 || failed) throw std::runtime_error(path + ": writing the tracking trace failed");
}

}  // namespace quadpips::app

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
  std::fprintf(f, "t,x,y,z,roll,pitch,yaw,on_reference,ref_x,ref_y,ref_z,err_x,err_y,err_z,contact_lf,contact_rf,contact_lh,contact_rh,violation\n");
  for (std::size_t i = 0; i < size_; ++i) {
    const TrackingSample& s = samples_[i];
    const bool r = s.on_reference;
    std::fprintf(f, "%.3f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%d,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%d,%d,%d,%d,%.4g\n", s.t, s.base[0], s.base[1],
                 s.base[2], s.rpy[0], s.rpy[1], s.rpy[2], r ? 1 : 0, s.reference[0], s.reference[1], s.reference[2],
                 r ? s.base[0] - s.reference[0] : 0.0, r ? s.base[1] - s.reference[1] : 0.0, r ? s.base[2] - s.reference[2] : 0.0,
                 s.contact[0] ? 1 : 0, s.contact[1] ? 1 : 0, s.contact[2] ? 1 : 0, s.contact[3] ? 1 : 0, s.violation);
  }
  const bool failed = std::ferror(f) != 0;
  if (std::fclose(f) != 0 || failed) throw std::runtime_error(path + ": writing the tracking trace failed");
}

}  // namespace quadpips::app

#include "core/net/onednn_engine.h"

namespace devo::net {

dnnl::engine& OnednnEngine() {
  static dnnl::engine engine(dnnl::engine::kind::cpu, 0);
  return engine;
}

}  // namespace devo::net

// The one oneDNN CPU engine devo's inference ops run on (packed_conv.cpp, max_pool.cpp).
// Private to core/net: only its .cpp files include oneDNN.
#pragma once

#include <oneapi/dnnl/dnnl.hpp>

namespace devo::net {

dnnl::engine& OnednnEngine();

}  // namespace devo::net

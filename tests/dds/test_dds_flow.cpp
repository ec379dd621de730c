// The flow controller of $NEUROSERVO_DDS_FLOW_MBPS (common/dds, docs/hosts.md): a bad value is
// refused naming the variable, and with a controller a frames pair larger than one period's bytes
// still arrives whole (the asynchronous frames writer sends through it). Domains: base 68 (68-69).
#include <neuroservo/dds/node.hpp>
#include <neuroservo/msgs/msgs.hpp>

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <thread>

#include "../support/process.hpp"

namespace dds = neuroservo::dds;
namespace msg = neuroservo::msg;
using namespace std::chrono_literals;

namespace {

/// Sets the variable for the case, removes it after (also on failure).
struct FlowEnv {
  explicit FlowEnv(const char* v) { setenv("NEUROSERVO_DDS_FLOW_MBPS", v, 1); }
  ~FlowEnv() { unsetenv("NEUROSERVO_DDS_FLOW_MBPS"); }
};

int domain() { return neuroservo::testing::test_domain(68); }

}  // namespace

TEST(DdsFlow, ABadRateIsRefusedNamingTheVariable) {
  for (const char* bad : {"fast", "0", "-5", "12x"}) {
    FlowEnv env(bad);
    try {
      dds::Node n("flow-bad", domain(), {"", "loopback"});
      FAIL() << bad << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("NEUROSERVO_DDS_FLOW_MBPS must be a rate in MB/s"),
                std::string::npos)
          << e.what();
    }
  }
  neuroservo::testing::clean_dds_shm(domain());
}

TEST(DdsFlow, AFramePairLargerThanOnePeriodArrivesWhole) {
  {
    // 1 MB/s in 10 ms periods: 10 kB a period, a 2 x 100 kB pair needs ~20 periods.
    FlowEnv env("1");
    dds::Node a("flow-pub", domain(), {"", "loopback"}), b("flow-sub", domain(), {"", "loopback"});
    std::atomic<std::size_t> bytes{0};
    dds::Reader<msg::CameraPair> r(b, "test/frames", "frames",
                                   [&](const msg::CameraPair& p, const dds::SampleMeta&) {
                                     bytes = p.camera1().data().size() + p.camera2().data().size();
                                   });
    dds::Writer<msg::CameraPair> w(a, "test/frames", "frames");
    ASSERT_TRUE(w.wait_for_matched(1, 10s));
    msg::CameraPair pair;
    for (auto* img : {&pair.camera1(), &pair.camera2()}) {
      img->width(400);
      img->height(250);
      img->data().assign(100000, 7);
    }
    ASSERT_TRUE(w.write(pair));
    const auto end = std::chrono::steady_clock::now() + 20s;
    while (bytes == 0 && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(10ms);
    EXPECT_EQ(bytes.load(), 200000u);
  }
  neuroservo::testing::clean_dds_shm(domain());
}

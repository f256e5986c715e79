#pragma once
/// Pinned sources (docs/faults.md): a role's samples are accepted only from the DDS writers of
/// the process that announced that role (a controller: that variant) for this vehicle in its
/// Status. The writer of a sample (its publication handle) leads to its participant, and the
/// participant to the Status it published (runtime::Bus). A sample of any other writer (a
/// participant that announced nothing, another role, another variant) is rejected, counted per
/// writer, and the writer is named once on stderr and in this process's Status detail.
#include <cstdint>
#include <map>
#include <string>

#include "quadsmc/runtime/node.hpp"

namespace quadsmc::runtime {

class SourcePins {
 public:
  /// `who`: the prefix of the stderr lines ("quadsmc-plant").
  SourcePins(Bus* bus, std::string who) : bus_(*bus), who_(std::move(who)) {}
  /// Whether the sample that `reader` took from writer `publication` comes from the process that
  /// announced `role` for this vehicle (`variant` >= 0: that controller variant). A rejected one
  /// is counted (and the Bus note updated). No allocation once a writer has been seen.
  bool Accept(const dds::ReaderBase& reader, dds::InstanceHandle publication, Role role,
              std::int32_t variant, const char* topic);
  /// Samples rejected so far, over every writer.
  [[nodiscard]] std::int64_t rejected() const { return rejected_; }
  /// Writers with rejected samples, by writer GUID.
  struct Foreign {
    std::string name;   // "writer G of participant P (pid N, host H, process X)"
    std::string topic;
    std::int64_t count{0};
  };
  [[nodiscard]] const std::map<dds::Guid, Foreign>& foreign() const { return foreign_; }

 private:
  void Reject(const dds::Guid& writer, const dds::Guid& participant, const char* topic,
              const std::string& why);
  struct WriterOf {
    dds::Guid writer;
    dds::Guid participant;
    bool waited{false};  // its Status was waited for once
  };
  static constexpr double kAnnounceWaitS = 0.3;
  Bus& bus_;
  std::string who_;
  std::map<dds::InstanceHandle, WriterOf> writers_;
  std::map<dds::Guid, Foreign> foreign_;
  std::int64_t rejected_{0};
};

}  // namespace quadsmc::runtime

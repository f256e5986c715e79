// Built-in discovery topics, endpoint QoS and the request/offered rules (see builtin.hpp).
#include "quadsmc/dds/builtin.hpp"

#include <dds/dds.h>
#include <fnmatch.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>

namespace quadsmc::dds {

static_assert(DDS_DURABILITY_QOS_POLICY_ID == 2 && DDS_DEADLINE_QOS_POLICY_ID == 4 &&
              DDS_RELIABILITY_QOS_POLICY_ID == 11 && DDS_DATA_REPRESENTATION_QOS_POLICY_ID == 25);

namespace {

Duration FromDds(dds_duration_t d) {
  return d == DDS_INFINITY ? kInfinite : Duration(d);
}

Guid ToGuid(const dds_guid_t& g) {
  Guid out;
  std::memcpy(out.v.data(), g.v, 16);
  return out;
}

/// Fills `v` from a Cyclone QoS; policies the QoS does not carry keep their current value.
void Fill(const dds_qos_t* q, QosView* v) {
  if (q == nullptr) return;
  dds_reliability_kind_t rk{};
  dds_duration_t d = 0;
  if (dds_qget_reliability(q, &rk, &d)) {
    v->reliability = rk == DDS_RELIABILITY_RELIABLE ? QosView::Reliability::kReliable
                                                    : QosView::Reliability::kBestEffort;
    v->max_blocking_time = FromDds(d);
  }
  dds_durability_kind_t dk{};
  if (dds_qget_durability(q, &dk)) v->durability = static_cast<QosView::Durability>(dk);
  dds_history_kind_t hk{};
  std::int32_t depth = 1;
  if (dds_qget_history(q, &hk, &depth)) {
    v->history = hk == DDS_HISTORY_KEEP_ALL ? QosView::History::kKeepAll : QosView::History::kKeepLast;
    v->depth = depth;
  }
  if (dds_qget_deadline(q, &d)) v->deadline = FromDds(d);
  if (dds_qget_latency_budget(q, &d)) v->latency_budget = FromDds(d);
  dds_ownership_kind_t ok{};
  if (dds_qget_ownership(q, &ok)) {
    v->ownership = ok == DDS_OWNERSHIP_EXCLUSIVE ? QosView::Ownership::kExclusive
                                                 : QosView::Ownership::kShared;
  }
  std::int32_t strength = 0;
  if (dds_qget_ownership_strength(q, &strength)) v->ownership_strength = strength;
  dds_liveliness_kind_t lk{};
  if (dds_qget_liveliness(q, &lk, &d)) {
    v->liveliness = static_cast<QosView::Liveliness>(lk);
    v->lease = FromDds(d);
  }
  dds_destination_order_kind_t dok{};
  if (dds_qget_destination_order(q, &dok)) {
    v->destination_order = dok == DDS_DESTINATIONORDER_BY_SOURCE_TIMESTAMP
                               ? QosView::DestinationOrder::kBySource
                               : QosView::DestinationOrder::kByReception;
  }
  dds_presentation_access_scope_kind_t scope{};
  bool coherent = false;
  bool ordered = false;
  if (dds_qget_presentation(q, &scope, &coherent, &ordered)) {
    v->access_scope = static_cast<QosView::AccessScope>(scope);
    v->coherent_access = coherent;
    v->ordered_access = ordered;
  }
  std::uint32_t n = 0;
  char** ps = nullptr;
  if (dds_qget_partition(q, &n, &ps)) {
    v->partitions.clear();
    for (std::uint32_t i = 0; i < n; ++i) {
      v->partitions.emplace_back(ps[i] != nullptr ? ps[i] : "");
      dds_free(ps[i]);
    }
    dds_free(ps);
  }
  void* ud = nullptr;
  std::size_t ud_size = 0;
  if (dds_qget_userdata(q, &ud, &ud_size)) {
    v->user_data.assign(static_cast<const char*>(ud), ud != nullptr ? ud_size : 0);
    dds_free(ud);
  }
  dds_data_representation_id_t* reps = nullptr;
  if (dds_qget_data_representation(q, &n, &reps)) {
    v->data_representation.clear();
    for (std::uint32_t i = 0; i < n; ++i) v->data_representation.push_back(reps[i]);
    dds_free(reps);
  }
}

const char* Name(QosView::Reliability r) {
  return r == QosView::Reliability::kReliable ? "RELIABLE" : "BEST_EFFORT";
}
const char* Name(QosView::Durability d) {
  switch (d) {
    case QosView::Durability::kVolatile: return "VOLATILE";
    case QosView::Durability::kTransientLocal: return "TRANSIENT_LOCAL";
    case QosView::Durability::kTransient: return "TRANSIENT";
    default: return "PERSISTENT";
  }
}
const char* Name(QosView::Ownership o) {
  return o == QosView::Ownership::kExclusive ? "EXCLUSIVE" : "SHARED";
}
const char* Name(QosView::Liveliness l) {
  switch (l) {
    case QosView::Liveliness::kAutomatic: return "AUTOMATIC";
    case QosView::Liveliness::kManualByParticipant: return "MANUAL_BY_PARTICIPANT";
    default: return "MANUAL_BY_TOPIC";
  }
}
const char* Name(QosView::DestinationOrder o) {
  return o == QosView::DestinationOrder::kBySource ? "BY_SOURCE_TIMESTAMP"
                                                   : "BY_RECEPTION_TIMESTAMP";
}
const char* Name(QosView::AccessScope s) {
  switch (s) {
    case QosView::AccessScope::kInstance: return "INSTANCE";
    case QosView::AccessScope::kTopic: return "TOPIC";
    default: return "GROUP";
  }
}
std::string RepName(std::int16_t r) {
  switch (r) {
    case DDS_DATA_REPRESENTATION_XCDR1: return "XCDR1";
    case DDS_DATA_REPRESENTATION_XML: return "XML";
    case DDS_DATA_REPRESENTATION_XCDR2: return "XCDR2";
    default: return "rep" + std::to_string(r);
  }
}
std::string Partitions(const std::vector<std::string>& ps) {
  if (ps.empty()) return "\"\" (default)";
  std::string out;
  for (const std::string& p : ps) out += (out.empty() ? "\"" : ", \"") + p + "\"";
  return out;
}
bool PartitionsIntersect(std::vector<std::string> a, std::vector<std::string> b) {
  if (a.empty()) a.emplace_back("");
  if (b.empty()) b.emplace_back("");
  for (const std::string& x : a) {
    for (const std::string& y : b) {
      if (x == y || fnmatch(x.c_str(), y.c_str(), 0) == 0 || fnmatch(y.c_str(), x.c_str(), 0) == 0) {
        return true;
      }
    }
  }
  return false;
}

std::int64_t StateOf(dds_instance_state_t s) {
  switch (s) {
    case DDS_NOT_ALIVE_DISPOSED_INSTANCE_STATE: return 1;
    case DDS_NOT_ALIVE_NO_WRITERS_INSTANCE_STATE: return 2;
    default: return 0;
  }
}

constexpr std::size_t kChunk = 64;

}  // namespace

// ----------------------------------------------------------------------------------- Guid

Guid Guid::Participant() const {
  Guid p = *this;
  p.v[12] = 0;
  p.v[13] = 0;
  p.v[14] = 1;
  p.v[15] = 0xc1;
  return p;
}

std::string Guid::ToString() const {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%02x%02x%02x%02x:%02x%02x%02x%02x:%02x%02x%02x%02x:%02x%02x%02x%02x",
                v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8], v[9], v[10], v[11], v[12],
                v[13], v[14], v[15]);
  return buf;
}

// -------------------------------------------------------------------------------- QosView

QosView QosView::Defaults(bool writer) {
  QosView v;
  if (writer) {
    v.reliability = Reliability::kReliable;
    v.max_blocking_time = std::chrono::milliseconds(100);
  }
  return v;
}

QosView QosView::Of(const Qos& qos, bool writer) {
  QosView v = Defaults(writer);
  Fill(qos.get(), &v);
  return v;
}

std::string FormatDuration(Duration d) {
  if (d == kInfinite) return "inf";
  const double ns = static_cast<double>(d.count());
  char buf[32];
  if (ns == 0) return "0";
  if (ns < 1e3) std::snprintf(buf, sizeof buf, "%g ns", ns);
  else if (ns < 1e6) std::snprintf(buf, sizeof buf, "%g us", ns / 1e3);
  else if (ns < 1e9) std::snprintf(buf, sizeof buf, "%g ms", ns / 1e6);
  else std::snprintf(buf, sizeof buf, "%g s", ns / 1e9);
  return buf;
}

std::string QosView::Describe() const {
  std::ostringstream o;
  o << (reliability == Reliability::kReliable ? "reliable" : "best-effort") << ' '
    << (history == History::kKeepAll ? "keep-all" : "keep-last " + std::to_string(depth)) << ' ';
  switch (durability) {
    case Durability::kVolatile: o << "volatile"; break;
    case Durability::kTransientLocal: o << "transient-local"; break;
    case Durability::kTransient: o << "transient"; break;
    case Durability::kPersistent: o << "persistent"; break;
  }
  if (deadline != kInfinite) o << " deadline " << FormatDuration(deadline);
  if (latency_budget != Duration(0)) o << " latency-budget " << FormatDuration(latency_budget);
  if (liveliness != Liveliness::kAutomatic || lease != kInfinite) {
    o << " liveliness " << Name(liveliness) << '/' << FormatDuration(lease);
  }
  if (ownership == Ownership::kExclusive) o << " exclusive(strength " << ownership_strength << ')';
  if (destination_order == DestinationOrder::kBySource) o << " by-source-timestamp";
  if (!partitions.empty()) o << " partitions " << Partitions(partitions);
  return o.str();
}

std::string QosPolicyName(std::uint32_t id) {
  static const char* const kNames[] = {"INVALID", "USER_DATA", "DURABILITY", "PRESENTATION",
                                       "DEADLINE", "LATENCY_BUDGET", "OWNERSHIP",
                                       "OWNERSHIP_STRENGTH", "LIVELINESS", "TIME_BASED_FILTER",
                                       "PARTITION", "RELIABILITY", "DESTINATION_ORDER", "HISTORY",
                                       "RESOURCE_LIMITS", "ENTITY_FACTORY", "WRITER_DATA_LIFECYCLE",
                                       "READER_DATA_LIFECYCLE", "TOPIC_DATA", "GROUP_DATA",
                                       "TRANSPORT_PRIORITY", "LIFESPAN", "DURABILITY_SERVICE",
                                       "PROPERTY", "TYPE_CONSISTENCY_ENFORCEMENT",
                                       "DATA_REPRESENTATION"};
  if (id < sizeof kNames / sizeof kNames[0]) return kNames[id];
  return "policy " + std::to_string(id);
}

std::vector<QosConflict> Incompatibilities(const QosView& w, const QosView& r) {
  std::vector<QosConflict> out;
  auto add = [&](std::uint32_t id, std::string offered, std::string requested, const char* rule) {
    out.push_back({QosPolicyName(id), id, std::move(offered), std::move(requested), rule});
  };
  if (w.reliability < r.reliability) {
    add(DDS_RELIABILITY_QOS_POLICY_ID, Name(w.reliability), Name(r.reliability),
        "the writer must offer at least the reliability the reader requests");
  }
  if (w.durability < r.durability) {
    add(DDS_DURABILITY_QOS_POLICY_ID, Name(w.durability), Name(r.durability),
        "the writer must offer at least the durability the reader requests");
  }
  if (w.deadline > r.deadline) {
    add(DDS_DEADLINE_QOS_POLICY_ID, FormatDuration(w.deadline), FormatDuration(r.deadline),
        "the writer's deadline period must be <= the reader's");
  }
  if (w.latency_budget > r.latency_budget) {
    add(DDS_LATENCYBUDGET_QOS_POLICY_ID, FormatDuration(w.latency_budget),
        FormatDuration(r.latency_budget), "the writer's latency budget must be <= the reader's");
  }
  if (w.ownership != r.ownership) {
    add(DDS_OWNERSHIP_QOS_POLICY_ID, Name(w.ownership), Name(r.ownership),
        "writer and reader must use the same ownership kind");
  }
  if (w.liveliness < r.liveliness || w.lease > r.lease) {
    add(DDS_LIVELINESS_QOS_POLICY_ID,
        std::string(Name(w.liveliness)) + " lease " + FormatDuration(w.lease),
        std::string(Name(r.liveliness)) + " lease " + FormatDuration(r.lease),
        "the writer's liveliness kind must be >= the reader's and its lease <= the reader's");
  }
  if (w.destination_order < r.destination_order) {
    add(DDS_DESTINATIONORDER_QOS_POLICY_ID, Name(w.destination_order), Name(r.destination_order),
        "the writer must order at least as strictly as the reader requests");
  }
  if (w.access_scope < r.access_scope || (r.coherent_access && !w.coherent_access) ||
      (r.ordered_access && !w.ordered_access)) {
    add(DDS_PRESENTATION_QOS_POLICY_ID, Name(w.access_scope), Name(r.access_scope),
        "the publisher's presentation scope/coherent/ordered access must cover the subscriber's");
  }
  if (!PartitionsIntersect(w.partitions, r.partitions)) {
    add(DDS_PARTITION_QOS_POLICY_ID, Partitions(w.partitions), Partitions(r.partitions),
        "writer and reader must share a partition");
  }
  const std::int16_t used =
      w.data_representation.empty() ? std::int16_t{DDS_DATA_REPRESENTATION_XCDR1}
                                    : w.data_representation.front();
  std::vector<std::int16_t> accepted = r.data_representation;
  if (accepted.empty()) accepted.push_back(DDS_DATA_REPRESENTATION_XCDR1);
  if (std::find(accepted.begin(), accepted.end(), used) == accepted.end()) {
    std::string acc;
    for (std::int16_t a : accepted) acc += (acc.empty() ? "" : ",") + RepName(a);
    add(DDS_DATA_REPRESENTATION_QOS_POLICY_ID, RepName(used), acc,
        "the reader must accept the writer's data representation");
  }
  return out;
}

// ------------------------------------------------------------------------------ Discovery

Discovery::Discovery(const Participant& participant) {
  self_ = GuidOf(participant.handle());
  participant_reader_ = Entity(Check(
      dds_create_reader(participant.handle(), DDS_BUILTIN_TOPIC_DCPSPARTICIPANT, nullptr, nullptr),
      "dds_create_reader", "DCPSParticipant"));
  publication_reader_ = Entity(Check(
      dds_create_reader(participant.handle(), DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr),
      "dds_create_reader", "DCPSPublication"));
  subscription_reader_ = Entity(Check(
      dds_create_reader(participant.handle(), DDS_BUILTIN_TOPIC_DCPSSUBSCRIPTION, nullptr, nullptr),
      "dds_create_reader", "DCPSSubscription"));
}

std::array<Handle, 3> Discovery::reader_handles() const noexcept {
  return {participant_reader_.handle(), publication_reader_.handle(),
          subscription_reader_.handle()};
}

bool Discovery::Poll() {
  bool changed = PollParticipants();
  changed = PollEndpoints(publication_reader_.handle(), true, &writers_) || changed;
  changed = PollEndpoints(subscription_reader_.handle(), false, &readers_) || changed;
  if (changed) last_change_ns_ = WallClockNs();
  return changed;
}

bool Discovery::PollParticipants() {
  bool changed = false;
  for (;;) {
    std::array<void*, kChunk> ptrs{};
    std::array<dds_sample_info_t, kChunk> infos{};
    const int n = Check(dds_take(participant_reader_.handle(), ptrs.data(), infos.data(), kChunk,
                                 kChunk),
                        "dds_take", "DCPSParticipant");
    for (int i = 0; i < n; ++i) {
      const dds_sample_info_t& si = infos[static_cast<std::size_t>(i)];
      const auto* s = static_cast<const dds_builtintopic_participant_t*>(ptrs[static_cast<std::size_t>(i)]);
      if (si.valid_data && si.instance_state == DDS_ALIVE_INSTANCE_STATE) {
        ParticipantInfo p;
        p.guid = ToGuid(s->key);
        p.handle = si.instance_handle;
        std::uint32_t np = 0;
        char** names = nullptr;
        if (dds_qget_propnames(s->qos, &np, &names)) {
          for (std::uint32_t j = 0; j < np; ++j) {
            char* value = nullptr;
            if (dds_qget_prop(s->qos, names[j], &value)) {
              p.properties[names[j]] = value != nullptr ? value : "";
              dds_free(value);
            }
            dds_free(names[j]);
          }
          dds_free(names);
        }
        auto prop = [&](const char* k) {
          const auto it = p.properties.find(k);
          return it == p.properties.end() ? std::string() : it->second;
        };
        p.host = prop("__Hostname");
        p.process = prop("__ProcessName");
        p.addresses = prop("__NetworkAddresses");
        const std::string pid = prop("__Pid");
        p.pid = pid.empty() ? -1 : std::atoi(pid.c_str());
        const auto old = participants_.find(p.guid);
        p.first_seen_ns = old != participants_.end() ? old->second.first_seen_ns : WallClockNs();
        handle_to_guid_[p.handle] = p.guid;
        participants_[p.guid] = std::move(p);
        changed = true;
      } else if (si.instance_state != DDS_ALIVE_INSTANCE_STATE) {
        const auto h = handle_to_guid_.find(si.instance_handle);
        if (h != handle_to_guid_.end()) {
          changed = participants_.erase(h->second) > 0 || changed;
          handle_to_guid_.erase(h);
        }
      }
    }
    if (n > 0) Check(dds_return_loan(participant_reader_.handle(), ptrs.data(), n), "dds_return_loan");
    if (n < static_cast<int>(kChunk)) return changed;
  }
}

bool Discovery::PollEndpoints(Handle reader, bool writer, std::map<Guid, EndpointInfo>* into) {
  bool changed = false;
  for (;;) {
    std::array<void*, kChunk> ptrs{};
    std::array<dds_sample_info_t, kChunk> infos{};
    const int n = Check(dds_take(reader, ptrs.data(), infos.data(), kChunk, kChunk), "dds_take",
                        writer ? "DCPSPublication" : "DCPSSubscription");
    for (int i = 0; i < n; ++i) {
      const dds_sample_info_t& si = infos[static_cast<std::size_t>(i)];
      const auto* s = static_cast<const dds_builtintopic_endpoint_t*>(ptrs[static_cast<std::size_t>(i)]);
      if (si.valid_data && si.instance_state == DDS_ALIVE_INSTANCE_STATE) {
        EndpointInfo e;
        e.guid = ToGuid(s->key);
        e.participant = ToGuid(s->participant_key);
        e.handle = si.instance_handle;
        e.participant_handle = s->participant_instance_handle;
        e.topic = s->topic_name != nullptr ? s->topic_name : "";
        e.type = s->type_name != nullptr ? s->type_name : "";
        e.writer = writer;
        e.qos = QosView::Defaults(writer);
        Fill(s->qos, &e.qos);
        const auto old = into->find(e.guid);
        e.first_seen_ns = old != into->end() ? old->second.first_seen_ns : WallClockNs();
        handle_to_guid_[e.handle] = e.guid;
        (*into)[e.guid] = std::move(e);
        changed = true;
      } else if (si.instance_state != DDS_ALIVE_INSTANCE_STATE) {
        const auto h = handle_to_guid_.find(si.instance_handle);
        if (h != handle_to_guid_.end()) {
          changed = into->erase(h->second) > 0 || changed;
          handle_to_guid_.erase(h);
        }
      }
    }
    if (n > 0) Check(dds_return_loan(reader, ptrs.data(), n), "dds_return_loan");
    if (n < static_cast<int>(kChunk)) return changed;
  }
}

// ---------------------------------------------------------------------------------- misc

Guid GuidOf(Handle entity) {
  dds_guid_t g{};
  Check(dds_get_guid(entity, &g), "dds_get_guid");
  return ToGuid(g);
}

std::int64_t WallClockNs() { return dds_time(); }

std::size_t TakeWithMetaRaw(const ReaderBase& reader, void* samples, std::size_t size,
                            std::size_t max, SampleMeta* meta) {
  auto* const base = static_cast<unsigned char*>(samples);
  std::array<void*, kChunk> ptrs{};
  std::array<dds_sample_info_t, kChunk> infos{};
  std::size_t got = 0;
  while (got < max) {
    const std::size_t want = std::min(kChunk, max - got);
    for (std::size_t i = 0; i < want; ++i) ptrs[i] = base + (got + i) * size;
    const auto n = static_cast<std::size_t>(
        Check(dds_take(reader.handle(), ptrs.data(), infos.data(), want,
                       static_cast<std::uint32_t>(want)),
              "dds_take"));
    const std::int64_t now = dds_time();
    for (std::size_t i = 0; i < n; ++i) {
      SampleMeta& m = meta[got + i];
      m.valid = infos[i].valid_data;
      m.state = static_cast<SampleMeta::State>(StateOf(infos[i].instance_state));
      m.source_ns = infos[i].source_timestamp;
      m.received_ns = now;
      m.instance = infos[i].instance_handle;
      m.publication = infos[i].publication_handle;
    }
    got += n;
    if (n < want) break;
  }
  return got;
}

namespace {
std::vector<dds_instance_handle_t> MatchedSubscriptions(const WriterBase& writer) {
  std::vector<dds_instance_handle_t> handles(16);
  for (;;) {
    const dds_return_t n = dds_get_matched_subscriptions(writer.handle(), handles.data(), handles.size());
    if (n < 0) throw Error("dds_get_matched_subscriptions", n);
    if (static_cast<std::size_t>(n) <= handles.size()) {
      handles.resize(static_cast<std::size_t>(n));
      return handles;
    }
    handles.resize(static_cast<std::size_t>(n));  // more matched than room: ask again
  }
}

/// The USER_DATA of every reader matched with `writer` now.
std::vector<std::string> MatchedReaderUserData(const WriterBase& writer) {
  std::vector<std::string> out;
  for (const dds_instance_handle_t h : MatchedSubscriptions(writer)) {
    dds_builtintopic_endpoint_t* e = dds_get_matched_subscription_data(writer.handle(), h);
    if (e == nullptr) continue;  // unmatched meanwhile
    QosView v;
    Fill(e->qos, &v);
    dds_builtintopic_free_endpoint(e);
    out.push_back(v.user_data);
  }
  return out;
}
}  // namespace

std::vector<Guid> MatchedReaderParticipants(const WriterBase& writer) {
  std::vector<Guid> out;
  for (const dds_instance_handle_t h : MatchedSubscriptions(writer)) {
    dds_builtintopic_endpoint_t* e = dds_get_matched_subscription_data(writer.handle(), h);
    if (e == nullptr) continue;  // unmatched meanwhile
    out.push_back(ToGuid(e->participant_key));
    dds_builtintopic_free_endpoint(e);
  }
  return out;
}

std::uint32_t MatchedRoleReaders(const WriterBase& writer) {
  std::uint32_t roles = 0;
  for (const std::string& u : MatchedReaderUserData(writer)) {
    if (u != kToolUserData && u != kRecorderUserData) ++roles;
  }
  return roles;
}

std::uint32_t MatchedReadersWith(const WriterBase& writer, const char* user_data) {
  std::uint32_t n = 0;
  for (const std::string& u : MatchedReaderUserData(writer)) n += u == user_data ? 1 : 0;
  return n;
}

std::optional<EndpointInfo> MatchedWriter(const ReaderBase& reader, InstanceHandle publication) {
  dds_builtintopic_endpoint_t* e = dds_get_matched_publication_data(reader.handle(), publication);
  if (e == nullptr) return std::nullopt;
  EndpointInfo out;
  out.guid = ToGuid(e->key);
  out.participant = ToGuid(e->participant_key);
  out.handle = publication;
  out.participant_handle = e->participant_instance_handle;
  out.topic = e->topic_name != nullptr ? e->topic_name : "";
  out.type = e->type_name != nullptr ? e->type_name : "";
  out.writer = true;
  out.qos = QosView::Defaults(true);
  Fill(e->qos, &out.qos);
  dds_builtintopic_free_endpoint(e);
  return out;
}

}  // namespace quadsmc::dds

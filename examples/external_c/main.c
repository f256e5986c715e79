/* quadsmc-external-c: an external controller variant of quadsmc in plain C11, written from the
 * wire contract (idl/quadsmc/msg.idl, types by idlc) and docs/external-controller.md only.
 *
 * It joins a running launch as a standby of the variant the scenario declares in
 * variants.external (wire id 200 + index), answers Command(k) + Telemetry(k) for every
 * PlantState(k) (lockstep), heartbeats its Status, enters bumplessly when the plant makes it
 * the active variant, and exits on SIGINT / SIGTERM or once the plant's Status says done.
 *
 * The law ("c-pd"): heading PD (plus a lateral term) and speed PI with the reference's
 * feed-forward, in the chained coordinates of the desired-heading frame; pitch lead-lag and
 * altitude hold as the paper's; Level D (--level-d) tracks the yaw rate through tau4.
 *
 *   quadsmc-external-c --tag TAG [--variant-id 200] [--vehicle 1]      (dds.isolation: tag)
 *   quadsmc-external-c --domain D ...                                   (dds.isolation: domain)
 *   quadsmc-external-c ...                    (neither: CYCLONEDDS_URI and --dds-domain configure DDS)
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <math.h>
#include <sched.h>
#include <signal.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "dds/dds.h"
#include "quadsmc/msg.h"

/* ---------------------------------------------------------------------------- options */

typedef struct Options {
  const char* tag;      /* Cyclone discovery tag of the run ("": none) */
  int domain;           /* --domain D: an isolated loopback domain without a tag (-1: not given) */
  int dds_domain;       /* the DDS domain id with --tag or CYCLONEDDS_URI (the run's dds.domain) */
  int32_t vehicle;      /* scenario.vehicle_id */
  int32_t variant;      /* the wire id: 200 + index in variants.external */
  const char* name;     /* for the log lines */
  bool level_d;         /* plant.model: level_d (yaw through tau4) */
  int rt_priority;      /* SCHED_FIFO priority (0: normal scheduling) */
  /* the vehicle and the paper's pitch / altitude loops (configs/paper.yaml) */
  double mass, gravity, iy, iz, drag;
  double pitch_gain_over_iy, pitch_zero_s, pitch_pole_s;
  double z_ref, alt_kp, alt_kd, yaw_rate_gain;
  /* the law */
  double heading_kp, heading_kd, derivative_tau_s, lateral_gain, yaw_rate_limit;
  double speed_kp, speed_ki, integral_limit, accel_limit;
  double offset_tau_s;  /* bumpless entry: decay of the transfer offsets */
} Options;

static void Defaults(Options* o) {
  memset(o, 0, sizeof *o);
  o->tag = "";
  o->domain = -1;
  o->dds_domain = 0;
  o->vehicle = 1;
  o->variant = 200;
  o->name = "c-pd";
  o->mass = 0.5;
  o->gravity = 9.81;
  o->iy = 1.5e-3;
  o->iz = 2.8e-3;
  o->drag = 0.0;
  o->pitch_gain_over_iy = 0.09;
  o->pitch_zero_s = 10.0;
  o->pitch_pole_s = 0.1;
  o->z_ref = 6.0;
  o->alt_kp = 4.0;
  o->alt_kd = 4.0;
  o->yaw_rate_gain = 50.0;
  o->heading_kp = 5.0;
  o->heading_kd = 0.02;
  o->derivative_tau_s = 0.01;
  o->lateral_gain = 1.0;
  o->yaw_rate_limit = 10.0;
  o->speed_kp = 20.0;
  o->speed_ki = 100.0;
  o->integral_limit = 5.0;
  o->accel_limit = 50.0;
  o->offset_tau_s = 0.5;
}

static void Usage(FILE* f) {
  fprintf(f,
          "usage: quadsmc-external-c [--tag TAG | --domain D] [options]\n"
          "An external quadsmc controller variant in C (docs/external-controller.md): joins a\n"
          "running launch as a standby; `quadsmc swap NAME` swaps it in and out.\n"
          "  --tag TAG          the run's discovery tag (quadsmc launch prints it)\n"
          "  --domain D         the run's DDS domain (dds.isolation: domain), no tag\n"
          "                     neither: CYCLONEDDS_URI configures DDS (domain --dds-domain)\n"
          "  --dds-domain N     DDS domain id with --tag / CYCLONEDDS_URI (the run's dds.domain; 0)\n"
          "  --variant-id ID    wire id: 200 + index of its name in variants.external (200)\n"
          "  --name NAME        its name in variants.external, for the log (c-pd)\n"
          "  --vehicle ID       scenario.vehicle_id (1)\n"
          "  --level-d          plant.model: level_d (the yaw rate through tau4)\n"
          "  --yaw-rate-gain K  Level D: the yaw-rate loop gain k_r (controller.yaw_rate_gain, 50)\n"
          "  --realtime-priority N  SCHED_FIFO priority N (scenario.mode: realtime runs the roles at\n"
          "                     scenario.realtime_priority, 20: an external at normal priority\n"
          "                     answers late there and its commands are dropped); 0: off (default)\n"
          "  --mass KG --gravity G --iy KGM2 --iz KGM2 --drag D   vehicle (the paper's)\n"
          "  --z-ref M          altitude held (6)\n"
          "  --heading-kp K --heading-kd K --lateral-gain K --speed-kp K --speed-ki K\n"
          "                     the law's gains (5, 0.02, 1, 20, 100)\n"
          "  --offset-tau S     bumpless entry: decay of the transfer offsets (0.5 s)\n"
          "  --help             this text\n"
          "Exit codes: 0 done (the plant finished, or SIGINT/SIGTERM), 2 bad input, 3 DDS failure\n"
          "or refused (another process holds this variant).\n");
}

static bool ParseDouble(const char* s, double* out) {
  char* end = NULL;
  errno = 0;
  const double v = strtod(s, &end);
  if (errno != 0 || end == s || *end != '\0' || !isfinite(v)) return false;
  *out = v;
  return true;
}

static bool ParseInt(const char* s, long lo, long hi, long* out) {
  char* end = NULL;
  errno = 0;
  const long v = strtol(s, &end, 10);
  if (errno != 0 || end == s || *end != '\0' || v < lo || v > hi) return false;
  *out = v;
  return true;
}

/* 0 ok, 1 --help, 2 bad input */
static int ParseArgs(int argc, char** argv, Options* o) {
  static const struct {
    const char* flag;
    size_t offset;
  } kDoubles[] = {
      {"--mass", offsetof(Options, mass)},         {"--gravity", offsetof(Options, gravity)},
      {"--iy", offsetof(Options, iy)},             {"--iz", offsetof(Options, iz)},
      {"--drag", offsetof(Options, drag)},         {"--z-ref", offsetof(Options, z_ref)},
      {"--heading-kp", offsetof(Options, heading_kp)},
      {"--heading-kd", offsetof(Options, heading_kd)},
      {"--lateral-gain", offsetof(Options, lateral_gain)},
      {"--speed-kp", offsetof(Options, speed_kp)}, {"--speed-ki", offsetof(Options, speed_ki)},
      {"--offset-tau", offsetof(Options, offset_tau_s)},
      {"--yaw-rate-gain", offsetof(Options, yaw_rate_gain)},
  };
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) return 1;
    if (strcmp(a, "--level-d") == 0) {
      o->level_d = true;
      continue;
    }
    bool takes_value = strcmp(a, "--tag") == 0 || strcmp(a, "--domain") == 0 || strcmp(a, "--dds-domain") == 0 ||
                       strcmp(a, "--variant-id") == 0 || strcmp(a, "--vehicle") == 0 || strcmp(a, "--name") == 0 ||
                       strcmp(a, "--realtime-priority") == 0;
    for (size_t k = 0; k < sizeof kDoubles / sizeof kDoubles[0]; ++k) {
      takes_value = takes_value || strcmp(a, kDoubles[k].flag) == 0;
    }
    if (!takes_value) {
      fprintf(stderr, "quadsmc-external-c: unknown option %s (--help)\n", a);
      return 2;
    }
    if (i + 1 >= argc) {
      fprintf(stderr, "quadsmc-external-c: %s: missing value (--help)\n", a);
      return 2;
    }
    const char* v = argv[++i];
    long n = 0;
    bool ok = true;
    bool known = true;
    if (strcmp(a, "--tag") == 0) {
      o->tag = v;
    } else if (strcmp(a, "--domain") == 0) {
      ok = ParseInt(v, 0, 230, &n);
      o->domain = (int)n;
    } else if (strcmp(a, "--dds-domain") == 0) {
      ok = ParseInt(v, 0, 230, &n);
      o->dds_domain = (int)n;
    } else if (strcmp(a, "--variant-id") == 0) {
      ok = ParseInt(v, 0, INT32_MAX, &n);
      o->variant = (int32_t)n;
    } else if (strcmp(a, "--vehicle") == 0) {
      ok = ParseInt(v, INT32_MIN, INT32_MAX, &n);
      o->vehicle = (int32_t)n;
    } else if (strcmp(a, "--name") == 0) {
      o->name = v;
    } else if (strcmp(a, "--realtime-priority") == 0) {
      ok = ParseInt(v, 0, 99, &n);
      o->rt_priority = (int)n;
    } else {
      known = false;
      for (size_t k = 0; k < sizeof kDoubles / sizeof kDoubles[0]; ++k) {
        if (strcmp(a, kDoubles[k].flag) == 0) {
          known = true;
          ok = ParseDouble(v, (double*)((char*)o + kDoubles[k].offset));
        }
      }
    }
    if (!known) {
      fprintf(stderr, "quadsmc-external-c: unknown option %s (--help)\n", a);
      return 2;
    }
    if (!ok) {
      fprintf(stderr, "quadsmc-external-c: %s: bad value '%s' (--help)\n", a, v);
      return 2;
    }
  }
  if (o->domain >= 0 && o->tag[0] != '\0') {
    fprintf(stderr, "quadsmc-external-c: --tag and --domain exclude each other\n");
    return 2;
  }
  if (!(o->mass > 0 && o->iy > 0 && o->iz > 0 && o->offset_tau_s > 0 && o->heading_kp > 0 &&
        o->speed_kp > 0 && o->drag >= 0)) {
    fprintf(stderr, "quadsmc-external-c: --mass, --iy, --iz, --offset-tau, --heading-kp, --speed-kp "
                    "must be > 0 and --drag >= 0\n");
    return 2;
  }
  return 0;
}

/* ------------------------------------------------------------------------------ the law */

static double Clamp(double v, double limit) { return v > limit ? limit : (v < -limit ? -limit : v); }

static double WrapAngle(double a) {
  const double two_pi = 6.283185307179586;
  double w = fmod(a + 3.141592653589793, two_pi);
  if (w <= 0.0) w += two_pi;
  return w - 3.141592653589793;
}

typedef struct Law {
  bool has_prev;
  double x0_prev, x0_dot;   /* heading error and its filtered rate */
  double integral;          /* speed integrator [m/s^2] */
  double pitch_q;           /* pitch lead-lag state */
  double u1_offset, yaw_offset;  /* bumpless transfer offsets, decaying */
} Law;

typedef struct Output {
  quadsmc_msg_Command cmd;
  quadsmc_msg_Telemetry tel;
} Output;

/* One step: PlantState(k) + Reference(k) -> Command(k), Telemetry(k). `enter`: the plant applies
 * this variant from this step on while it applied another one last step: align to the applied
 * command (PlantState.applied_*) and let the difference decay. */
static void Step(const Options* o, const quadsmc_msg_PlantState* p, const quadsmc_msg_Reference* r,
                 double dt, bool enter, Law* st, Output* out) {
  /* Chained coordinates in the desired-heading frame (x0 heading error, x1 lateral and x2
   * forward velocity error in the body frame). */
  const double x0 = WrapAngle(p->psi - r->psi);
  const double cp = cos(r->psi), sp = sin(r->psi);
  const double ex = p->vx - r->vx, ey = p->vy - r->vy;
  const double ef = cp * ex + sp * ey, el = cp * ey - sp * ex;
  const double sx0 = sin(x0), cx0 = cos(x0);
  const double x1 = ef * sx0 - el * cx0;
  const double x2 = ef * cx0 + el * sx0;
  const double ax = r->ax + o->drag * r->vx, ay = r->ay + o->drag * r->vy;
  const double a_f = cp * ax + sp * ay, a_l = cp * ay - sp * ax;

  /* Heading: PD on x0 (filtered rate), the lateral term drives x1 to 0. */
  const double raw_rate = st->has_prev ? WrapAngle(x0 - st->x0_prev) / dt : 0.0;
  st->x0_dot += (dt / (o->derivative_tau_s + dt)) * (raw_rate - st->x0_dot);
  const double u0 = Clamp(-(o->heading_kp * x0 + o->heading_kd * st->x0_dot) - o->lateral_gain * x1 * x2,
                          o->yaw_rate_limit);
  /* Speed: the reference's acceleration along the body axis, then PI on x2 (anti-windup). */
  const double u1_bar = a_f * cx0 + a_l * sx0 - o->speed_kp * x2;
  /* Bumpless entry, u1: the integrator takes the difference to the applied command (it holds
   * what the previous law was compensating, a disturbance); what its clamp cannot take becomes
   * a decaying offset. The yaw rate gets a decaying offset. */
  if (enter) {
    st->integral = Clamp(p->applied_forward_accel - u1_bar, o->integral_limit);
    st->u1_offset = p->applied_forward_accel - Clamp(u1_bar + st->integral, o->accel_limit);
    st->yaw_offset = p->applied_yaw_rate - (r->psi_rate + u0);
  }
  const double unsat = u1_bar + st->integral;
  const double u1_law = Clamp(unsat, o->accel_limit);
  const double push = -dt * o->speed_ki * x2;
  if (!((unsat > o->accel_limit && push > 0.0) || (unsat < -o->accel_limit && push < 0.0))) {
    st->integral = Clamp(st->integral + push, o->integral_limit);
  }
  const double yaw_law = r->psi_rate + u0;

  /* The first applied command equals the last applied one; the offsets then decay. */
  const double u1 = u1_law + st->u1_offset;
  const double yaw_rate = yaw_law + st->yaw_offset;
  const double decay = exp(-dt / o->offset_tau_s);
  st->u1_offset *= decay;
  st->yaw_offset *= decay;
  if (fabs(st->u1_offset) < 1e-12) st->u1_offset = 0.0;
  if (fabs(st->yaw_offset) < 1e-12) st->yaw_offset = 0.0;

  /* Pitch lead-lag and altitude hold (the paper's loops). */
  const double e_theta = r->theta - p->theta;
  const double k_theta = o->pitch_gain_over_iy * o->iy;
  const double ratio = o->pitch_zero_s / o->pitch_pole_s;
  const double tau3 = k_theta * (ratio * e_theta + (1.0 - ratio) * st->pitch_q);
  st->pitch_q += (1.0 - exp(-dt / o->pitch_pole_s)) * (e_theta - st->pitch_q);
  const double a_z = -o->alt_kp * (p->z - o->z_ref) - o->alt_kd * p->vz;
  const double tau1 = o->mass * (o->gravity + a_z) / cos(p->theta);
  double tau4 = 0.0;
  if (o->level_d) {
    const double u0_cmd = yaw_rate - r->psi_rate;
    const double u0_measured = p->psi_rate - r->psi_rate;
    tau4 = o->iz * (r->psi_accel - o->heading_kp * u0_measured - o->yaw_rate_gain * (u0_measured - u0_cmd));
  }
  st->x0_prev = x0;
  st->has_prev = true;

  quadsmc_msg_Command* c = &out->cmd;
  memset(c, 0, sizeof *c);
  c->vehicle_id = o->vehicle;
  c->tick = p->tick;
  c->t = p->t;
  c->variant = o->variant;
  c->yaw_rate = yaw_rate;
  c->forward_accel = u1;
  c->tau1 = tau1;
  c->tau3 = tau3;
  c->tau4 = tau4;

  /* Telemetry: every field finite (the monitor refuses NaN). This law has no sliding surface:
   * s2 is its speed error x2 (what the monitor's s2 criteria then judge), s1 = z1 = 0. */
  quadsmc_msg_Telemetry* t = &out->tel;
  memset(t, 0, sizeof *t);
  t->vehicle_id = o->vehicle;
  t->tick = p->tick;
  t->t = p->t;
  t->variant = o->variant;
  t->phase = 1;
  t->x0 = x0;
  t->x1 = x1;
  t->x2 = x2;
  t->s2 = x2;
  t->u0 = yaw_rate - r->psi_rate;
  t->u1 = u1;
  t->u1_bar = u1_bar;
  t->u1_tilde = st->integral;
  t->d2 = 1.0;
  t->yaw_rate = yaw_rate;
  t->forward_accel = u1;
  t->tau1 = tau1;
  t->tau3 = tau3;
  t->tau4 = tau4;
}

/* ------------------------------------------------------------------------------ the node */

static volatile sig_atomic_t g_stop = 0;
static void OnSignal(int sig) {
  (void)sig;
  g_stop = 1;
}

static double Now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void SleepMs(int ms) {
  struct timespec ts = {ms / 1000, (long)(ms % 1000) * 1000000L};
  nanosleep(&ts, NULL);
}

static void SetText(char* dst, size_t size, const char* src) {
  snprintf(dst, size, "%s", src);
}

/* The Cyclone config of a local launch (as quadsmc's tools build it): loopback only, unicast
 * discovery of 127.0.0.1, participant index auto, the run's tag (none with --domain). */
static void ConfigXml(const char* tag, char* xml, size_t size) {
  char tag_xml[256] = "";
  if (tag[0] != '\0') snprintf(tag_xml, sizeof tag_xml, "<Tag>%s</Tag>", tag);
  snprintf(xml, size,
           "<CycloneDDS xmlns=\"https://cdds.io/config\"><Domain id=\"any\">"
           "<General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces>"
           "<AllowMulticast>false</AllowMulticast></General>"
           "<Discovery><ParticipantIndex>auto</ParticipantIndex>"
           "<MaxAutoParticipantIndex>30</MaxAutoParticipantIndex>"
           "<Peers><Peer Address=\"127.0.0.1\"/></Peers>%s"
           "<LeaseDuration>2000 ms</LeaseDuration></Discovery>"
           "</Domain></CycloneDDS>",
           tag_xml);
}

enum { kRolePlant = 0, kRoleController = 3 };
enum { kStarting = 0, kReady = 1, kRunning = 2, kDone = 3, kFailed = 4 };
#define REF_RING 8192   /* > dds.window + the Reference writer's history (2048 by default) */
#define STATE_QUEUE 4096
#define BATCH 64

typedef struct Node {
  Options o;
  dds_entity_t participant, ws;
  dds_entity_t states, refs, status_in;   /* readers */
  dds_entity_t commands, telemetry, status_out;  /* writers */
  dds_entity_t states_cond, refs_cond;
  quadsmc_msg_Status me;
  double started;
  char plant_hash[20], plant_version[16];
} Node;

static int Fail(const char* what, dds_return_t rc) {
  fprintf(stderr, "quadsmc-external-c: %s: %s\n", what, dds_strretcode(rc));
  return 3;
}

static void PublishStatus(Node* n, int32_t state, int64_t tick, double t, bool active, const char* detail) {
  quadsmc_msg_Status* s = &n->me;
  s->state = state;
  s->tick = tick;
  s->t = t;
  s->active = active ? 1 : 0;
  s->uptime_s = Now() - n->started;
  SetText(s->config_hash, sizeof s->config_hash, n->plant_hash);
  SetText(s->version, sizeof s->version, n->plant_version);
  SetText(s->detail, sizeof s->detail, detail);
  dds_write(n->status_out, s);
}

/* Takes the Status samples; returns the plant's state (-1: none seen), remembers its config
 * hash and version, and counts other live processes that announced this variant. */
static int TakeStatus(Node* n, int* rivals) {
  static int plant_state = -1;
  void* ptrs[BATCH];
  quadsmc_msg_Status buf[BATCH];
  dds_sample_info_t info[BATCH];
  for (int i = 0; i < BATCH; ++i) ptrs[i] = &buf[i];
  dds_return_t got;
  while ((got = dds_take(n->status_in, ptrs, info, BATCH, BATCH)) > 0) {
    for (int i = 0; i < got; ++i) {
      if (!info[i].valid_data || buf[i].vehicle_id != n->o.vehicle) continue;
      if (buf[i].role == kRolePlant) {
        plant_state = buf[i].state;
        SetText(n->plant_hash, sizeof n->plant_hash, buf[i].config_hash);
        SetText(n->plant_version, sizeof n->plant_version, buf[i].version);
      } else if (rivals != NULL && buf[i].role == kRoleController && buf[i].variant == n->o.variant &&
                 buf[i].pid != n->me.pid && buf[i].state < kDone) {
        ++*rivals;
      }
    }
  }
  return plant_state;
}

static dds_entity_t Topic(dds_entity_t pp, const dds_topic_descriptor_t* desc, const char* name) {
  return dds_create_topic(pp, desc, name, NULL, NULL);
}

static int Setup(Node* n) {
  const Options* o = &n->o;
  dds_domainid_t domain = (dds_domainid_t)(o->domain >= 0 ? o->domain : o->dds_domain);
  if (o->tag[0] != '\0' || o->domain >= 0) {
    char xml[2048];
    ConfigXml(o->tag, xml, sizeof xml);
    const dds_entity_t d = dds_create_domain(domain, xml);
    if (d < 0) return Fail("dds_create_domain", d);
  }
  n->participant = dds_create_participant(domain, NULL, NULL);
  if (n->participant < 0) return Fail("dds_create_participant", n->participant);
  const dds_entity_t t_state = Topic(n->participant, &quadsmc_msg_PlantState_desc, "quadsmc_PlantState");
  const dds_entity_t t_ref = Topic(n->participant, &quadsmc_msg_Reference_desc, "quadsmc_Reference");
  const dds_entity_t t_cmd = Topic(n->participant, &quadsmc_msg_Command_desc, "quadsmc_Command");
  const dds_entity_t t_tel = Topic(n->participant, &quadsmc_msg_Telemetry_desc, "quadsmc_Telemetry");
  const dds_entity_t t_status = Topic(n->participant, &quadsmc_msg_Status_desc, "quadsmc_Status");
  if (t_state < 0 || t_ref < 0 || t_cmd < 0 || t_tel < 0 || t_status < 0) return Fail("dds_create_topic", -1);

  /* Data: reliable, keep-all, volatile (the lockstep streams lose nothing). */
  dds_qos_t* data = dds_create_qos();
  dds_qset_reliability(data, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(data, DDS_HISTORY_KEEP_ALL, DDS_LENGTH_UNLIMITED);
  /* Reference: transient-local too, so a process that joins late gets the steps guidance has
   * already published ahead of the plant. */
  dds_qos_t* ref = dds_create_qos();
  dds_copy_qos(ref, data);
  dds_qset_durability(ref, DDS_DURABILITY_TRANSIENT_LOCAL);
  /* Status: reliable, transient-local, keep-last 1 per process (key vehicle, role, pid). */
  dds_qos_t* status = dds_create_qos();
  dds_qset_reliability(status, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_durability(status, DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(status, DDS_HISTORY_KEEP_LAST, 1);

  n->status_out = dds_create_writer(n->participant, t_status, status, NULL);
  n->status_in = dds_create_reader(n->participant, t_status, status, NULL);
  n->states = dds_create_reader(n->participant, t_state, data, NULL);
  n->refs = dds_create_reader(n->participant, t_ref, ref, NULL);
  n->commands = dds_create_writer(n->participant, t_cmd, data, NULL);
  n->telemetry = dds_create_writer(n->participant, t_tel, data, NULL);
  dds_delete_qos(data);
  dds_delete_qos(ref);
  dds_delete_qos(status);
  if (n->status_out < 0 || n->status_in < 0 || n->states < 0 || n->refs < 0 || n->commands < 0 ||
      n->telemetry < 0) {
    return Fail("creating the readers and writers", -1);
  }
  n->ws = dds_create_waitset(n->participant);
  n->states_cond = dds_create_readcondition(n->states, DDS_ANY_STATE);
  n->refs_cond = dds_create_readcondition(n->refs, DDS_ANY_STATE);
  dds_waitset_attach(n->ws, n->states_cond, 0);
  dds_waitset_attach(n->ws, n->refs_cond, 1);

  quadsmc_msg_Status* s = &n->me;
  memset(s, 0, sizeof *s);
  s->vehicle_id = o->vehicle;
  s->role = kRoleController;
  s->pid = (int32_t)getpid();
  s->variant = o->variant;
  s->waiting_tick = -1;
  s->waiting_role = -1;
  s->verdict = -1;
  char host[64] = "?";
  if (gethostname(host, sizeof host - 1) != 0) SetText(host, sizeof host, "?");
  SetText(s->host, sizeof s->host, host);
  return 0;
}

static bool Matched(dds_entity_t writer) {
  dds_publication_matched_status_t st;
  return dds_get_publication_matched_status(writer, &st) == DDS_RETCODE_OK && st.current_count >= 1;
}

static bool ReaderMatched(dds_entity_t reader) {
  dds_subscription_matched_status_t st;
  return dds_get_subscription_matched_status(reader, &st) == DDS_RETCODE_OK && st.current_count >= 1;
}

int main(int argc, char** argv) {
  Node n;
  memset(&n, 0, sizeof n);
  Defaults(&n.o);
  const int prc = ParseArgs(argc, argv, &n.o);
  if (prc == 1) {
    Usage(stdout);
    return 0;
  }
  if (prc != 0) return prc;
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = OnSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, NULL);
  sigaction(SIGTERM, &sa, NULL);
  n.started = Now();
  if (n.o.rt_priority > 0) {  /* before the participant: Cyclone's threads inherit it */
    struct sched_param sp;
    memset(&sp, 0, sizeof sp);
    sp.sched_priority = n.o.rt_priority;
    if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
      fprintf(stderr, "quadsmc-external-c: --realtime-priority %d: %s (needs CAP_SYS_NICE or an "
              "RLIMIT_RTPRIO)\n", n.o.rt_priority, strerror(errno));
      return 3;
    }
  }
  if (Setup(&n) != 0) return 3;
  fprintf(stderr, "quadsmc-external-c: %s (variant %d) of vehicle %d, pid %d, %s%s\n", n.o.name,
          (int)n.o.variant, (int)n.o.vehicle, (int)getpid(),
          n.o.domain >= 0 ? "domain isolation" : n.o.tag[0] != '\0' ? "tag " : "CYCLONEDDS_URI",
          n.o.domain >= 0 ? "" : n.o.tag);

  /* Announce first: the plant and the monitor accept this process's samples only once they have
   * its Status (pinned sources). Then wait for the run's endpoints. */
  PublishStatus(&n, kStarting, -1, 0.0, false, "waiting for discovery");
  const double t_discovery = Now();
  while (!(Matched(n.commands) && Matched(n.telemetry) && ReaderMatched(n.states) && ReaderMatched(n.refs))) {
    if (g_stop) goto out;
    if (Now() - t_discovery > 15.0) {
      fprintf(stderr, "quadsmc-external-c: no run found within 15 s (wrong --tag / --domain?)\n");
      PublishStatus(&n, kFailed, -1, 0.0, false, "no run found");
      dds_delete(n.participant);
      return 3;
    }
    SleepMs(5);
  }
  /* One process per variant: another live one that announced it holds it. */
  {
    int rivals = 0;
    const double t0 = Now();
    while (Now() - t0 < 0.3) {
      TakeStatus(&n, &rivals);
      SleepMs(10);
    }
    if (rivals > 0) {
      fprintf(stderr, "quadsmc-external-c: refused: variant %d of vehicle %d is already held by "
              "another process\n", (int)n.o.variant, (int)n.o.vehicle);
      PublishStatus(&n, kFailed, -1, 0.0, false, "refused: the variant is held by another process");
      dds_delete(n.participant);
      return 3;
    }
  }
  PublishStatus(&n, kReady, -1, 0.0, false, "");

  {
    static quadsmc_msg_Reference ref_ring[REF_RING];
    static int64_t ref_tick[REF_RING];
    static quadsmc_msg_PlantState queue[STATE_QUEUE];
    for (int i = 0; i < REF_RING; ++i) ref_tick[i] = -1;
    size_t q_head = 0, q_len = 0;
    quadsmc_msg_PlantState sbuf[BATCH];
    quadsmc_msg_Reference rbuf[BATCH];
    void* sptr[BATCH];
    void* rptr[BATCH];
    dds_sample_info_t info[BATCH];
    for (int i = 0; i < BATCH; ++i) {
      sptr[i] = &sbuf[i];
      rptr[i] = &rbuf[i];
    }
    Law law;
    memset(&law, 0, sizeof law);
    int64_t done = -1;
    double done_t = 0.0;
    bool active = false;
    double last_beat = 0.0;
    long long answered = 0;
    int write_errors = 0;
    while (!g_stop) {
      dds_waitset_wait(n.ws, NULL, 0, DDS_MSECS(50));
      dds_return_t got;
      while ((got = dds_take(n.refs, rptr, info, BATCH, BATCH)) > 0) {
        for (int i = 0; i < got; ++i) {
          if (!info[i].valid_data || rbuf[i].vehicle_id != n.o.vehicle || rbuf[i].tick < 0) continue;
          const size_t slot = (size_t)(rbuf[i].tick % REF_RING);
          ref_ring[slot] = rbuf[i];
          ref_tick[slot] = rbuf[i].tick;
        }
      }
      while (q_len + BATCH <= STATE_QUEUE && (got = dds_take(n.states, sptr, info, BATCH, BATCH)) > 0) {
        for (int i = 0; i < got; ++i) {
          if (!info[i].valid_data || sbuf[i].vehicle_id != n.o.vehicle) continue;
          queue[(q_head + q_len++) % STATE_QUEUE] = sbuf[i];
        }
      }
      while (q_len > 0) {
        const quadsmc_msg_PlantState* p = &queue[q_head];
        const size_t slot = (size_t)(p->tick % REF_RING);
        if (p->tick <= done) {  /* answered already */
          q_head = (q_head + 1) % STATE_QUEUE;
          --q_len;
          continue;
        }
        if (ref_tick[slot] != p->tick) break;  /* wait for Reference(k) */
        if (done < 0) {
          fprintf(stderr, "quadsmc-external-c: joined the run at step %lld as a standby\n", (long long)p->tick);
        }
        const double dt = p->tick > 0 ? p->t / (double)p->tick : 1e-3;
        const bool now_active = p->active_variant == n.o.variant;
        const bool enter = now_active && p->applied_variant != n.o.variant && p->applied_variant >= 0;
        Output out;
        Step(&n.o, p, &ref_ring[slot], dt, enter, &law, &out);
        if (enter) {
          fprintf(stderr, "quadsmc-external-c: active from step %lld (after variant %d): aligned to the "
                  "applied command (integrator %.4g m/s^2, offsets u1 %.3g m/s^2, yaw rate %.3g rad/s, "
                  "decaying with tau %.3g s)\n",
                  (long long)p->tick, (int)p->applied_variant, law.integral, law.u1_offset, law.yaw_offset,
                  n.o.offset_tau_s);
        } else if (active && !now_active) {
          fprintf(stderr, "quadsmc-external-c: standby again from step %lld (variant %d active)\n",
                  (long long)p->tick, (int)p->active_variant);
        }
        active = now_active;
        /* Telemetry first, then the command (the monitor logs a command with its telemetry). */
        const dds_return_t wt = dds_write(n.telemetry, &out.tel);
        const dds_return_t wc = dds_write(n.commands, &out.cmd);
        if ((wt != DDS_RETCODE_OK || wc != DDS_RETCODE_OK) && write_errors++ < 5) {
          /* reliable KEEP_ALL: a reader that does not keep up blocks the write (1 s at most) */
          fprintf(stderr, "quadsmc-external-c: step %lld: write failed: Telemetry %s, Command %s\n",
                  (long long)p->tick, dds_strretcode(wt), dds_strretcode(wc));
        }
        ++answered;
        done = p->tick;
        done_t = p->t;
        q_head = (q_head + 1) % STATE_QUEUE;
        --q_len;
      }
      if (Now() - last_beat > 0.25) {  /* heartbeat: at least every 0.25 s */
        last_beat = Now();
        const int plant = TakeStatus(&n, NULL);
        PublishStatus(&n, kRunning, done, done_t, active, "");
        if (plant >= kDone) {
          fprintf(stderr, "quadsmc-external-c: the plant is done; answered %lld steps (last %lld)\n",
                  answered, (long long)done);
          break;
        }
      }
    }
    if (g_stop) fprintf(stderr, "quadsmc-external-c: interrupted at step %lld\n", (long long)done);
    PublishStatus(&n, kDone, done, done_t, false, "");
  }
out:
  SleepMs(50);  /* let the last Status go out */
  dds_delete(n.participant);
  return 0;
}

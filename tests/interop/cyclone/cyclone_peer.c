/* meshsense-cyclone-peer: an outside DDS participant (Eclipse Cyclone DDS, C, types generated from
 * our idl/ by Cyclone's own idlc) that reads or writes one known sample of each of the 13 topic
 * types, the way any third-party participant would join a meshsense domain (docs/topics.md,
 * "Joining from another DDS implementation").
 *
 *   --read     takes every topic type and checks every field against the known values; prints
 *              "<Type> intact" per type, exits 0 once all 13 arrived intact, 1 on a changed field
 * or at the timeout. Per-node topics are read in partition "n*" and, beside it, by a reader in the
 * default partition: what that reader got is printed at the end
 *              ("default partition: N samples"), as the evidence that per-node data is partitioned.
 *   --write    writes the known samples every 20 ms until the timeout (per-node topics in partition
 *              "n<--node>"); with --xcdr2 the writers' data representation is XCDR2 instead of
 *              Cyclone's default XCDR1. Prints "<Type> matched" when a writer first matches a
 * reader and "<Type> incompatible qos <policy>" when a reader is refused over a QoS policy. With
 * --until-decided it stops (exit 0) once every writer has matched a reader or been refused by one
 * over a policy other than the partition (a default-partition reader).
 *
 * The known values are those of tests/integration/sample_fill.h, written here again on purpose: the
 * point is that two implementations of the same IDL agree. Fields are compared through Cyclone's
 * own XCDR1 serializer (dds_stream_write): two samples of these types serialize to the same bytes
 * exactly when every field is equal (bounded strings are zero-filled, sequences carry their
 * length).
 *
 * Network: --config names the Cyclone XML (loopback.xml: 127.0.0.1 only, no multicast, unicast
 * peers); it is handed to dds_create_domain, so no environment variable can widen it. */

#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "dds/dds.h"
#include "dds/ddsi/ddsi_cdrstream.h"
#include "dds/ddsi/q_protocol.h"
#include "estimate.h"
#include "health.h"
#include "measurement.h"
#include "mesh.h"
#include "vehicle.h"

enum { kTopics = 13, kPlanSteps = 10, kRanges = 32, kBatch = 24, kCounters = 32, kVehicles = 4 };

/* ---- the known values (tests/integration/sample_fill.h) -------------------------------------- */

static meshsense_msg_SensorPose fill_pose(double k) {
  meshsense_msg_SensorPose p = {101.5 + k, -202.25 - k, 100.0 + k, (float)(0.75 + k)};
  return p;
}

static meshsense_msg_RssiSample fill_sample(uint64_t seq) {
  meshsense_msg_RssiSample s;
  memset(&s, 0, sizeof s);
  s.seq = seq;
  s.stamp_ns = 1700000000123456789LL + (int64_t)seq;
  s.emitter_id = 7;
  s.rssi_dbm = -71.5f;
  s.pose = fill_pose((double)seq);
  s.flags = 0x03;
  return s;
}

static meshsense_msg_VehicleState vehicle_state;
static meshsense_msg_Plan plan;
static double plan_rates[kPlanSteps];
static meshsense_msg_PlanPoint plan_points[kPlanSteps];
static meshsense_msg_RssiMeasurement rssi;
static meshsense_msg_BearingMeasurement bearing;
static meshsense_msg_BackfillRequest backfill;
static meshsense_msg_SeqRange backfill_ranges[kRanges];
static meshsense_msg_MeasurementBatch batch;
static meshsense_msg_RssiSample batch_samples[kBatch];
static meshsense_msg_TargetEstimate estimate;
static meshsense_msg_Heartbeat heartbeat;
static meshsense_msg_LinkStatus link_status;
static meshsense_msg_LinkModel link_model;
static meshsense_msg_ServiceHealth health;
static meshsense_msg_Counter health_counters[kCounters];
static meshsense_msg_SimClock sim_clock;
static meshsense_msg_DeliveryReport delivery;
static meshsense_msg_VehicleDelivery delivery_vehicles[kVehicles];

static void fill_all(void) {
  meshsense_msg_VehicleState* v = &vehicle_state;
  v->vehicle_id = 3;
  v->stamp_ns = 1700000000000000001LL;
  v->node_id = 3;
  v->x_m = 1.5;
  v->y_m = -2.5;
  v->z_m = 120.0;
  v->psi_rad = 0.3;
  v->speed_mps = 14.0;
  v->turn_rate_rps = -0.2;
  v->roll_rad = 0.1;
  v->mode = meshsense_msg_MODE_LOITER;
  v->plan_epoch = 42;

  meshsense_msg_Plan* p = &plan;
  p->vehicle_id = 2;
  p->stamp_ns = 5;
  p->node_id = 2;
  p->epoch = 17;
  p->start_ns = 1700000000500000000LL;
  p->dt_s = 1.0;
  p->x0_m = 10;
  p->y0_m = 20;
  p->psi0_rad = -1.0;
  p->speed_mps = 18;
  p->altitude_m = 100;
  for (int i = 0; i < kPlanSteps; ++i) {
    plan_rates[i] = 0.01 * i - 0.05;
    plan_points[i].x_m = (float)i;
    plan_points[i].y_m = (float)-i;
    plan_points[i].psi_rad = 0.1f * (float)i;
  }
  p->turn_rates = (dds_sequence_double){kPlanSteps, kPlanSteps, plan_rates, false};
  p->predicted = (dds_sequence_meshsense_msg_PlanPoint){kPlanSteps, kPlanSteps, plan_points, false};
  p->utility = 3.25;
  p->planning_time_s = 0.012;
  p->evaluations = 5000;
  p->priority = 2;
  p->flags = 1;

  rssi.vehicle_id = 1;
  rssi.node_id = 1;
  rssi.sample = fill_sample(99);

  bearing.vehicle_id = 1;
  bearing.node_id = 1;
  bearing.seq = 5;
  bearing.stamp_ns = 77;
  bearing.target_id = 2;
  bearing.bearing_rad = -2.9;
  bearing.sigma_rad = 0.1745;
  bearing.pose = fill_pose(3);

  backfill.vehicle_id = 2;
  backfill.stamp_ns = 88;
  backfill.node_id = 0;
  backfill.request_id = 12;
  backfill.highest_seen = 5000;
  for (uint64_t i = 0; i < kRanges; ++i) {
    backfill_ranges[i].first = 100 * i + 1;
    backfill_ranges[i].last = 100 * i + 50;
  }
  backfill.missing =
      (dds_sequence_meshsense_msg_SeqRange){kRanges, kRanges, backfill_ranges, false};
  backfill.include_newer = false;

  batch.vehicle_id = 2;
  batch.stamp_ns = 99;
  batch.node_id = 2;
  batch.request_id = 12;
  batch.chunk = 3;
  batch.last = true;
  for (uint64_t i = 0; i < kBatch; ++i) batch_samples[i] = fill_sample(1000 + i);
  batch.samples = (dds_sequence_meshsense_msg_RssiSample){kBatch, kBatch, batch_samples, false};

  estimate.emitter_id = 4;
  estimate.estimator = meshsense_msg_ESTIMATOR_BATCH;
  estimate.stamp_ns = 123;
  estimate.node_id = 0;
  const double mean[4] = {1250.0, -30.0, 11.5, 3.5};
  memcpy(estimate.mean, mean, sizeof mean);
  for (int i = 0; i < 16; ++i) estimate.covariance[i] = (i % 5 == 0) ? 10.0 + i : 0.5 * i;
  estimate.measurements = 12345;
  estimate.late = 321;

  heartbeat = (meshsense_msg_Heartbeat){2, 4000000000u, 1, 1.f, 2.f, 3.f, 1000, 7};
  link_status = (meshsense_msg_LinkStatus){2, 0, 9, 0.415, 30, 30, 461, -1};
  link_model =
      (meshsense_msg_LinkModel){0, 10, 461, 195, 0.085, meshsense_msg_LINK_FITTED, 500, 0.05, -0.4};

  health.node_id = 1;
  snprintf(health.service, sizeof health.service, "ingest");
  health.stamp_ns = 11;
  health.state = meshsense_msg_STATE_DEGRADED;
  snprintf(health.detail, sizeof health.detail, "serial device /dev/ttyUSB0 missing");
  health.uptime_s = 12.5;
  health.pid = 4242;
  health.rss_bytes = 1 << 24;
  for (int i = 0; i < kCounters; ++i) {
    snprintf(health_counters[i].name, sizeof health_counters[i].name, "counter_%d", i);
    health_counters[i].value = (uint64_t)i * 1000;
  }
  health.counters =
      (dds_sequence_meshsense_msg_Counter){kCounters, kCounters, health_counters, false};

  delivery.node_id = 0;
  delivery.stamp_ns = 12;
  for (uint32_t v = 1; v <= kVehicles; ++v)
    delivery_vehicles[v - 1] =
        (meshsense_msg_VehicleDelivery){v, 1000 * v, 990 * v, 900 * v, 90 * v, 10 * v,
                                        5 * v, 3 * v, 2 * v};
  delivery.vehicles =
      (dds_sequence_meshsense_msg_VehicleDelivery){kVehicles, kVehicles, delivery_vehicles, false};

  sim_clock = (meshsense_msg_SimClock){1700000000000000000LL, 1700000000000000777LL, 10.0, true};
}

/* ---- the topics: name, type, partition rule and QoS of deploy/qos/meshsense.xml ---------------
 */

struct Topic {
  const char* name;
  const dds_topic_descriptor_t* desc;
  const void* expected;
  int per_node;        /* written in "n<node>", read in "n*" (common/dds/topics.h) */
  int reliable;        /* else best effort */
  int transient_local; /* else volatile */
  int depth;           /* keep last */
  dds_entity_t topic, reader, default_reader, writer;
  int intact, matched;
  uint64_t incompatible; /* bit i: a reader refused this writer over QoS policy id i */
  uint32_t default_samples;
};

#define TOPIC(type, sample, node, rel, tl, keep)                                                \
  {                                                                                             \
    .name = #type, .desc = &meshsense_msg_##type##_desc, .expected = &sample, .per_node = node, \
    .reliable = rel, .transient_local = tl, .depth = keep                                       \
  }
static struct Topic topics[kTopics] = {
    TOPIC(VehicleState, vehicle_state, 1, 0, 0, 1), TOPIC(Plan, plan, 1, 1, 1, 1),
    TOPIC(RssiMeasurement, rssi, 1, 0, 0, 64),      TOPIC(BearingMeasurement, bearing, 1, 0, 0, 64),
    TOPIC(BackfillRequest, backfill, 1, 1, 1, 1),   TOPIC(MeasurementBatch, batch, 1, 1, 0, 64),
    TOPIC(TargetEstimate, estimate, 0, 1, 1, 1),    TOPIC(Heartbeat, heartbeat, 1, 0, 0, 1),
    TOPIC(LinkStatus, link_status, 1, 1, 0, 1),     TOPIC(LinkModel, link_model, 0, 1, 1, 1),
    TOPIC(ServiceHealth, health, 1, 0, 0, 1),       TOPIC(SimClock, sim_clock, 0, 0, 0, 1),
    TOPIC(DeliveryReport, delivery, 1, 0, 0, 1),
};
#undef TOPIC

static dds_qos_t* endpoint_qos(const struct Topic* t, int xcdr2) {
  dds_qos_t* q = dds_create_qos();
  if (t->reliable)
    dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  else
    dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_durability(
      q, t->transient_local ? DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, t->depth);
  if (xcdr2) {
    const dds_data_representation_id_t r[1] = {DDS_DATA_REPRESENTATION_XCDR2};
    dds_qset_data_representation(q, 1, r);
  }
  return q;
}

static dds_entity_t partitioned(dds_entity_t participant, int subscriber, const char* partition) {
  dds_qos_t* q = dds_create_qos();
  if (partition) dds_qset_partition1(q, partition);
  const dds_entity_t e = subscriber ? dds_create_subscriber(participant, q, NULL)
                                    : dds_create_publisher(participant, q, NULL);
  dds_delete_qos(q);
  return e;
}

/* 1 when `got` has every field of `want` (compared through the XCDR1 serializer). */
static int same_fields(const struct Topic* t, const void* got, const void* want) {
  dds_ostream_t a, b;
  dds_ostream_init(&a, 0, CDR_ENC_VERSION_1);
  dds_ostream_init(&b, 0, CDR_ENC_VERSION_1);
  dds_stream_write(&a, (const char*)got, t->desc->m_ops);
  dds_stream_write(&b, (const char*)want, t->desc->m_ops);
  const int same = a.m_index == b.m_index && memcmp(a.m_buffer, b.m_buffer, a.m_index) == 0;
  if (!same) {
    uint32_t at = 0;
    while (at < a.m_index && at < b.m_index && a.m_buffer[at] == b.m_buffer[at]) ++at;
    printf("%s: first difference at serialized byte %u (sizes %u, %u)\n", t->name, at, a.m_index,
           b.m_index);
  }
  dds_ostream_fini(&a);
  dds_ostream_fini(&b);
  return same;
}

static const char* policy_name(uint32_t id) {
  switch (id) {
    case DDS_PARTITION_QOS_POLICY_ID:
      return "partition";
    case DDS_RELIABILITY_QOS_POLICY_ID:
      return "reliability";
    case DDS_DURABILITY_QOS_POLICY_ID:
      return "durability";
    case DDS_DATA_REPRESENTATION_QOS_POLICY_ID:
      return "data_representation";
    case DDS_TYPE_CONSISTENCY_ENFORCEMENT_QOS_POLICY_ID:
      return "type_consistency";
    default:
      return "other";
  }
}

static int64_t now_ns(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (int64_t)ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

static char* read_file(const char* path) {
  FILE* f = fopen(path, "rb");
  if (!f) return NULL;
  fseek(f, 0, SEEK_END);
  const long n = ftell(f);
  fseek(f, 0, SEEK_SET);
  char* text = malloc((size_t)n + 1);
  if (text && fread(text, 1, (size_t)n, f) != (size_t)n) {
    free(text);
    text = NULL;
  }
  if (text) text[n] = 0;
  fclose(f);
  return text;
}

static volatile sig_atomic_t stop = 0;
static void on_signal(int sig) {
  (void)sig;
  stop = 1;
}

static int usage(void) {
  fprintf(stderr,
          "usage: meshsense-cyclone-peer --read|--write --config FILE [--suffix S] [--timeout s]"
          " [--node N] [--xcdr2] [--until-decided] [--domain D]\n");
  return 2;
}

int main(int argc, char** argv) {
  int read_mode = 0, write_mode = 0, xcdr2 = 0, until_decided = 0;
  const char *suffix = "", *config = NULL;
  double timeout = 30;
  unsigned node = 0, domain = 0;
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    const char* v = i + 1 < argc ? argv[i + 1] : NULL;
    if (!strcmp(a, "--read"))
      read_mode = 1;
    else if (!strcmp(a, "--write"))
      write_mode = 1;
    else if (!strcmp(a, "--xcdr2"))
      xcdr2 = 1;
    else if (!strcmp(a, "--until-decided"))
      until_decided = 1;
    else if (!strcmp(a, "--suffix") && v)
      suffix = argv[++i];
    else if (!strcmp(a, "--config") && v)
      config = argv[++i];
    else if (!strcmp(a, "--timeout") && v)
      timeout = atof(argv[++i]);
    else if (!strcmp(a, "--node") && v)
      node = (unsigned)atoi(argv[++i]);
    else if (!strcmp(a, "--domain") && v)
      domain = (unsigned)atoi(argv[++i]);
    else
      return usage();
  }
  if (read_mode == write_mode || !config) return usage();
  signal(SIGTERM, on_signal);
  signal(SIGINT, on_signal);
  setvbuf(stdout, NULL, _IOLBF, 0);

  char* xml = read_file(config);
  if (!xml) {
    fprintf(stderr, "cannot read %s\n", config);
    return 2;
  }
  const dds_entity_t dom = dds_create_domain(domain, xml);
  free(xml);
  if (dom < 0) {
    fprintf(stderr, "dds_create_domain: %s\n", dds_strretcode(dom));
    return 2;
  }
  const dds_entity_t participant = dds_create_participant(domain, NULL, NULL);
  if (participant < 0) {
    fprintf(stderr, "dds_create_participant: %s\n", dds_strretcode(participant));
    return 2;
  }
  fill_all();
  char own_partition[16];
  snprintf(own_partition, sizeof own_partition, "n%u", node);
  const dds_entity_t sub_nodes = partitioned(participant, 1, "n*");
  const dds_entity_t sub_default = partitioned(participant, 1, NULL);
  const dds_entity_t pub_node = partitioned(participant, 0, own_partition);
  const dds_entity_t pub_default = partitioned(participant, 0, NULL);

  for (int i = 0; i < kTopics; ++i) {
    struct Topic* t = &topics[i];
    char name[128];
    snprintf(name, sizeof name, "%s%s", t->name, suffix);
    t->topic = dds_create_topic(participant, t->desc, name, NULL, NULL);
    if (t->topic < 0) {
      fprintf(stderr, "topic %s: %s\n", name, dds_strretcode(t->topic));
      return 2;
    }
    dds_qos_t* q = endpoint_qos(t, xcdr2);
    if (read_mode) {
      t->reader = dds_create_reader(t->per_node ? sub_nodes : sub_default, t->topic, q, NULL);
      if (t->per_node) t->default_reader = dds_create_reader(sub_default, t->topic, q, NULL);
      if (t->reader < 0 || t->default_reader < 0) {
        fprintf(stderr, "reader %s: %s\n", name, dds_strretcode(t->reader));
        return 2;
      }
    } else {
      t->writer = dds_create_writer(t->per_node ? pub_node : pub_default, t->topic, q, NULL);
      if (t->writer < 0) {
        fprintf(stderr, "writer %s: %s\n", name, dds_strretcode(t->writer));
        return 2;
      }
    }
    dds_delete_qos(q);
  }

  const int64_t deadline = now_ns() + (int64_t)(timeout * 1e9);
  int intact = 0, failed = 0, decided = 0;
  const uint64_t not_partition = ~(1ull << DDS_PARTITION_QOS_POLICY_ID);
  while (!stop && now_ns() < deadline && !failed && (write_mode || intact < kTopics) &&
         !(until_decided && decided == kTopics)) {
    decided = 0;
    for (int i = 0; i < kTopics; ++i) {
      struct Topic* t = &topics[i];
      if (write_mode) {
        dds_publication_matched_status_t m;
        if (!t->matched && dds_get_publication_matched_status(t->writer, &m) == 0 &&
            m.current_count > 0) {
          t->matched = 1;
          printf("%s matched\n", t->name);
        }
        dds_offered_incompatible_qos_status_t iq;
        if (dds_get_offered_incompatible_qos_status(t->writer, &iq) == 0 && iq.total_count > 0 &&
            iq.last_policy_id < 64 && !(t->incompatible & (1ull << iq.last_policy_id))) {
          t->incompatible |= 1ull << iq.last_policy_id;
          printf("%s incompatible qos %s\n", t->name, policy_name(iq.last_policy_id));
        }
        dds_write(t->writer, t->expected);
        if (t->matched || (t->incompatible & not_partition)) ++decided;
        continue;
      }
      void* samples[1] = {NULL};
      dds_sample_info_t info;
      while (dds_take(t->reader, samples, &info, 1, 1) > 0) {
        if (info.valid_data) {
          if (!same_fields(t, samples[0], t->expected)) {
            printf("%s: received with a field changed\n", t->name);
            failed = 1;
          } else if (!t->intact) {
            t->intact = 1;
            ++intact;
            printf("%s intact\n", t->name);
          }
        }
        dds_return_loan(t->reader, samples, 1);
        samples[0] = NULL;
      }
      if (t->default_reader) {
        while (dds_take(t->default_reader, samples, &info, 1, 1) > 0) {
          if (info.valid_data) ++t->default_samples;
          dds_return_loan(t->default_reader, samples, 1);
          samples[0] = NULL;
        }
      }
    }
    dds_sleepfor(DDS_MSECS(20));
  }
  int rc = 0;
  if (read_mode) {
    uint32_t in_default = 0;
    for (int i = 0; i < kTopics; ++i) {
      if (!topics[i].intact) printf("%s never arrived\n", topics[i].name);
      in_default += topics[i].default_samples;
    }
    printf("default partition: %u samples\n", in_default);
    rc = (failed || intact < kTopics) ? 1 : 0;
  } else if (until_decided && decided < kTopics) {
    printf("undecided at the timeout: %d of %d writers decided\n", decided, kTopics);
    rc = 1;
  }
  dds_delete(dom);
  return rc;
}

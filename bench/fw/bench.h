/**
 * @file bench.h
 * @brief The AVR bench firmware's op interface (see bench/README.md, "Adding an operation").
 *
 * An operation group is one file bench/fw/ops_<group>.c defining `void bench_group_<group>(void)`
 * (the build finds it by its name). It calls, for each operation,
 *
 *   bench_run_op(PSTR("key|impl|component,component"), setup, run);
 *   bench_missing(PSTR("key|impl|component"));   // module not there yet: reported as "missing"
 *
 *  - key: the operation, shared by its fixed and float versions (the report pairs them), e.g.
 *    "madgwick_marg"; impl: "fixed" or "float"; components: source/object base names whose flash
 *    the report sums for this op, e.g. "qahrs_madgwick,qahrs_vec,qahrs_mul_avr".
 *  - setup(): untimed, once (NULL allowed). run(i): vector i (0..BENCH_NVEC-1): load the inputs
 *    (bench_sample(i) and friends, untimed), then QAHRS_AVRSIM_START(); the operation;
 *    QAHRS_AVRSIM_STOP(); and keep results live (store them in a global or bench_sink()).
 */
#ifndef BENCH_H
#define BENCH_H

#include <avr/pgmspace.h>
#include <stddef.h>
#include <stdint.h>

#include "bench_traj.h"
#include "qahrs_avrsim_fw.h"

/** The current sample (RAM copy of bench_traj[i]), filled by bench_sample(). */
extern bench_sample_t bench_cur;

/** Copy bench_traj[i] (PROGMEM) into bench_cur. Untimed helper; returns &bench_cur. */
const bench_sample_t *bench_sample(uint16_t i);

/** The true attitude at sample i, Q1.15 (w x y z). Untimed; firmware that never calls it does not
 * carry the 2 KB table. */
void bench_truth_q15(uint16_t i, int16_t q[4]);

/** Keep a 32-bit result live (the optimiser cannot drop the computation that produced it). */
void bench_sink(const void *p, uint8_t n);

/** Run one operation over all BENCH_NVEC vectors (see file comment). */
void bench_run_op(const char *desc_P, void (*setup)(void), void (*run)(uint16_t i));

/** Report an operation whose module is not built yet. */
void bench_missing(const char *desc_P);

#endif /* BENCH_H */

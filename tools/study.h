#pragma once
/// @file study.h
/// @brief Monte-Carlo consistency studies: `rolab study STUDY.yaml --out DIR [--jobs N] [--shard K/N]`
/// and `rolab merge DIR... --out DIR`. The study file is described in scenarios/study.h.
///
/// A run is one `rolab run` of the study's scenario with a variation's overrides and the seed
/// runSeed(study seed, run index); unit u = variation·runs + run (0-based) belongs to shard K of N
/// when u mod N = K − 1. Each run is a child process of the same binary (a crash, an exception or
/// a time-out ends that run only), at most --jobs at a time.
///
/// Study folder (a contract `rolab merge` and tools/plot_study.py read):
///   study.json                  the resolved study (variations with their overrides and estimator
///                               labels, scenario hash, shard); a restart checks it matches
///   runs/vVVV/rRRRRR/           one finished run, renamed into place from a staging folder:
///     entry.json                {variation, run, seed (text), status "ok"|"failed", reason,
///                                command (re-runs this run alone with `rolab run`), wall_s}
///     run/                      the `rolab run --no-video` folder (pipeline.h), when it finished
///     stderr.txt                the run's diagnostics
///   summary.json, summary.csv, summary.md   per variation and estimator (below)
///   anees.csv                   per variation, estimator and step: ANEES of pose and beacons, bounds
///   runs.csv                    variation,run,seed,status,reason,folder
///   plots/                      NEES with bounds and error distributions (tools/plot_study.py)
///   report.html                 the summary, diagnostics (failed and diverged runs), plots and study.json
///                               in one self-contained page (tools/report.h)
///
/// Summary of a variation and estimator, over its finished runs (failed runs are listed apart):
///  - path error of a run = RMS of pos_error_m over its steps; final error = last pos_error_m;
///    beacon error = beacon RMSE at the last step; each given as mean, median and 95th percentile
///    over runs (percentiles interpolate linearly between order statistics, NumPy's default);
///  - a run diverged when its pos_error_m exceeds divergence_threshold_m at some step (or is not
///    finite); divergence rate = diverged / finished. Diverged runs stay in every other statistic;
///  - pose ANEES at step k = mean of nees_pose over the runs with a value at k (N_k of them), with
///    the two-sided 95 % bounds [χ²_{3N_k}(0.025), χ²_{3N_k}(0.975)] / N_k (Bar-Shalom et al. 2001);
///    beacon ANEES likewise with n = 2 over (run, mapped beacon) pairs, from beacon_errors.csv
///    (nees_mean × mapped); "inside" = fraction of steps with a value whose ANEES lies within;
///    the time average and "inside" count steps from the study's burn_in_s on;
///  - NIS = Σ NIS / Σ ranges used over all runs (time-averaged NIS per scalar range, m = 1), with
///    the χ²_M bounds for the M ranges.
/// Summaries hold no times, paths or host data and are sorted by variation, estimator and run, so
/// sharded + merged, interrupted + resumed and uninterrupted studies give byte-identical files.
///
/// Where the parts live: the folder's data and the summary in eval/study_summary.h, the
/// statistics in eval/consistency.h, the runs as child processes in tools/study_runs.h.
#include <string>
#include <vector>

namespace rolab::tools {

int studyCommand(const std::vector<std::string>& args);
int mergeCommand(const std::vector<std::string>& args);

}  // namespace rolab::tools

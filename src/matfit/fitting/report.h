// The HTML report of a fit or a study (issue 19; docs/cli.md, "report"): one report.html that a
// browser opens without anything else, its images in OUTDIR/report/ beside it. For a fit: per view
// the target, the fit and a false-colour difference with its scale; the convergence (best error
// against evaluations, log scale, from trace.csv); the parameters with their truth and percent
// errors, noise-only uncertainty and profile intervals, the ones the data barely constrains; the
// settings, seed, timings and machine. For a study: the paper's Figure 1 panels (mean percent
// error against each swept setting, from summary.csv) and the table.
#pragma once

#include <string>

namespace matfit::fitting {

// Writes OUTDIR/report.html (and OUTDIR/report/*.png) from a fit's folder: result.json, trace.csv,
// and the views' scenes and targets as result.json names them (paths as the fit was given them),
// re-rendered with the fitted material. Returns the report's path. InputError naming the file for
// a folder without a fit or a view whose files are gone.
std::string write_fit_report(const std::string& outdir);

// The same for a study's folder (summary.csv, study.csv).
std::string write_study_report(const std::string& outdir);

// Writes the report of whichever OUTDIR holds (a fit's result.json or a study's summary.csv).
std::string write_report(const std::string& outdir);

}  // namespace matfit::fitting

// [export] in nightsky.toml: where the stats document goes for other tools (docs/monitoring.md).
// The Prometheus textfile is rendered by pipeline/prometheus_text.hpp; this header is the plain
// setting, kept apart so that the configuration does not pull in the JSON library.
#pragma once

#include "nightsky/pipeline/layer.hpp"

#include <string>

namespace nightsky {

/// [export]: figures for other tools (docs/monitoring.md).
struct ExportConfig {
  /// [export.prometheus_textfile] node-exporter textfile rewritten at every stats interval
  /// (atomically, mode 0644); empty: off.
  std::string prometheus_textfile;
};

}  // namespace nightsky

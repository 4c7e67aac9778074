// kinema_dataset generate's options: every DatasetConfig field on a command line, with its
// range checked as the command line is parsed.
#pragma once

#include <CLI/CLI.hpp>

#include "model/dataset/dataset_writer.h"

namespace kinema::model {

// Adds --count, --seed, --threads, --families, --min-seconds, --max-seconds, --two-segment,
// --follow-locomotion, --follow-families, --follow-moving, --family-weight NAME=FACTOR,
// --layered, --three-segment, --digits and --distances to `generate`, each writing into
// `config`.
void AddDatasetOptions(CLI::App& generate, DatasetConfig& config);

}  // namespace kinema::model

#pragma once
// quadsmc batch CONFIG ..., batch merge, batch plot (tools/batch, docs/batch.md).
namespace quadsmc::cli {
/// argv[0] is "batch". Returns the exit code (docs/batch.md): 0 done, 2 bad input, 3 failure.
int BatchMain(int argc, char** argv);
}  // namespace quadsmc::cli

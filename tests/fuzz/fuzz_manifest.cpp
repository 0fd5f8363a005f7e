// libFuzzer target: manifest validation and planning, with every real stage.
// Any input must end in a Manifest and a Plan or in a ManifestError: no
// crash, no hang, no runaway memory (plans are bounded at 100,000 jobs).
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

#include "pipeline/manifest.hpp"
#include "pipeline/plan.hpp"
#include "pipeline/registry/registry.hpp"

namespace {

const chromasweep::registry::Catalogue& catalogue() {
    static const chromasweep::registry::Catalogue c = [] {
        chromasweep::registry::Catalogue out;
        chromasweep::registry::register_stages(out);
        return out;
    }();
    return c;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    try {
        const auto m = chromasweep::pipeline::parse_manifest(text, "fuzz.json", std::filesystem::temp_directory_path(), catalogue().stages);
        chromasweep::pipeline::PlanOptions o;
        o.max_jobs = 100000;
        chromasweep::pipeline::make_plan(m, o);
    } catch (const chromasweep::pipeline::ManifestError&) {
        // A rejected manifest: the expected outcome of most inputs.
    }
    return 0;
}

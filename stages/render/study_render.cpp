#include "stages/render/study_render.hpp"

#include <algorithm>
#include <list>
#include <memory>
#include <mutex>
#include <tuple>

#include "stages/render/renderer.hpp"
#include "stages/render/study_scene.hpp"

namespace chromasweep::render {
namespace {

// The centre hits of a shape, camera and size: any material's renderer of
// that shape can use them (CentreHits).
using HitsKey = std::tuple<StudyShape, int, int, int>;

// What a Renderer is built from, but for the camera and the lights, which
// render() takes from each job: every camera and lighting of a shape and
// material renders the same objects.
bool same_but_view(const Scene& a, const Scene& b) {
    return a.primitives == b.primitives && a.ambient == b.ambient && a.exposure == b.exposure && a.background == b.background;
}

// The entry of `list` that `match` picks, moved to the front (the most
// recently used), or nullptr. The memo's mutex held.
template <class Entry, class Match>
Entry* most_recent(std::list<Entry>& list, Match match) {
    const auto it = std::find_if(list.begin(), list.end(), match);
    if (it == list.end()) return nullptr;
    list.splice(list.begin(), list, it);
    return &list.front();
}

struct Memo {
    std::mutex m;
    struct Entry {
        HitsKey key;
        std::shared_ptr<const CentreHits> hits;
    };
    std::list<Entry> hits;  // most recently used first
    std::size_t bytes = 0;
    struct Built {
        Scene scene;
        std::shared_ptr<const Renderer> renderer;
    };
    std::list<Built> renderers;  // most recently used first
    StudyMemoCounts counts;
};

Memo& memo() {
    static Memo m;
    return m;
}

std::shared_ptr<const CentreHits> hits_for(const StudySceneParams& p, const Renderer& r, const Camera& cam, int threads) {
    Memo& mm = memo();
    const HitsKey key{p.shape, p.camera, p.width, p.height};
    const auto ours = [&key](const Memo::Entry& e) { return e.key == key; };
    {
        std::lock_guard<std::mutex> g(mm.m);
        if (const Memo::Entry* e = most_recent(mm.hits, ours)) {
            ++mm.counts.reused;
            return e->hits;
        }
    }
    auto hits = std::make_shared<const CentreHits>(r.centre_hits(cam, threads));
    std::lock_guard<std::mutex> g(mm.m);
    ++mm.counts.traced;
    const std::size_t b = hits->bytes();
    if (b > kStudyMemoBytes) return hits;
    if (std::any_of(mm.hits.begin(), mm.hits.end(), ours)) return hits;  // another thread traced it too
    while (!mm.hits.empty() && mm.bytes + b > kStudyMemoBytes) {
        mm.bytes -= mm.hits.back().hits->bytes();
        mm.hits.pop_back();
    }
    mm.hits.push_front({key, hits});
    mm.bytes += b;
    return hits;
}

std::shared_ptr<const Renderer> renderer_for(const Scene& scene) {
    Memo& mm = memo();
    const auto ours = [&scene](const Memo::Built& b) { return same_but_view(b.scene, scene); };
    {
        std::lock_guard<std::mutex> g(mm.m);
        if (const Memo::Built* b = most_recent(mm.renderers, ours)) {
            ++mm.counts.renderers_reused;
            return b->renderer;
        }
    }
    auto r = std::make_shared<const Renderer>(scene);
    std::lock_guard<std::mutex> g(mm.m);
    ++mm.counts.renderers_built;
    if (std::any_of(mm.renderers.begin(), mm.renderers.end(), ours)) return r;  // another thread built it too
    if (mm.renderers.size() >= kStudyMemoRenderers) mm.renderers.pop_back();
    mm.renderers.push_front({scene, r});
    return r;
}

}  // namespace

LabelledImage render_study(const StudyRenderParams& p) {
    const Scene scene = study_scene(p.scene);
    const auto renderer = renderer_for(scene);
    const auto hits = hits_for(p.scene, *renderer, scene.camera, p.options.threads);
    return renderer->render(scene.camera, scene.lights, *hits, p.options).image;
}

StudyMemoCounts study_memo_counts() {
    Memo& mm = memo();
    std::lock_guard<std::mutex> g(mm.m);
    StudyMemoCounts c = mm.counts;
    c.bytes = mm.bytes;
    c.entries = mm.hits.size();
    c.renderers = mm.renderers.size();
    return c;
}

void clear_study_memo() {
    Memo& mm = memo();
    std::lock_guard<std::mutex> g(mm.m);
    mm.hits.clear();
    mm.bytes = 0;
    mm.renderers.clear();
}

}  // namespace chromasweep::render

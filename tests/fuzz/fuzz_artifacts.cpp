// libFuzzer target: the decoders of every stored type. The first byte picks
// the decoder, the rest is the record. Any input must decode or be refused
// with std::runtime_error (or std::invalid_argument); what decodes must
// encode and decode again to the same bytes.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <stdexcept>
#include <vector>

#include "stages/backproject.hpp"
#include "stages/clipping.hpp"
#include "stages/cluster.hpp"
#include "stages/convert.hpp"
#include "stages/image.hpp"
#include "stages/search/search.hpp"
#include "stages/templates.hpp"

namespace {

template <class T, class Decode, class Encode>
void round_trip(std::span<const std::uint8_t> bytes, Decode decode, Encode encode) {
    T value;
    try {
        value = decode(bytes);
    } catch (const std::runtime_error&) {
        return;  // refused: fine
    } catch (const std::invalid_argument&) {
        return;
    }
    const std::vector<std::uint8_t> again = encode(value);
    const T back = decode(again);
    if (encode(back) != again) std::abort();  // not a fixed point: the codec loses or invents something
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace chromasweep;
    if (size == 0) return 0;
    const std::span<const std::uint8_t> rest(data + 1, size - 1);
    switch (data[0] % 7) {
        case 0: round_trip<CellCounts>(rest, decode_cell_counts, encode_cell_counts); break;
        case 1: round_trip<Templates>(rest, decode_templates, encode_templates); break;
        case 2: round_trip<Detections>(rest, decode_detections, encode_detections); break;
        case 3: round_trip<Discriminability>(rest, decode_discriminability, encode_discriminability); break;
        case 4: round_trip<search::TrialRecord>(rest, search::decode_trial, search::encode_trial); break;
        case 5: round_trip<Clipping>(rest, decode_clipping, encode_clipping); break;
        case 6: round_trip<LabelledImage>(rest, decode_labelled_image, encode_labelled_image); break;
    }
    return 0;
}

#include "pipeline/registry/types.hpp"

#include <stdexcept>

namespace chromasweep::pipeline {

template <>
const DataType& data_type<LabelledImage>() {
    return stored_type<LabelledImage, encode_labelled_image, decode_labelled_image>("LabelledImage");
}

template <>
const DataType& data_type<NormalisedImage>() {
    static const DataType t{
        "NormalisedImage",
        [](const void*) -> std::vector<std::uint8_t> { throw std::logic_error("a NormalisedImage is a view and is never stored"); },
        [](std::span<const std::uint8_t>) -> std::shared_ptr<const void> { throw std::logic_error("a NormalisedImage is a view and is never stored"); }};
    return t;
}

template <>
const DataType& data_type<CellCounts>() {
    return stored_type<CellCounts, encode_cell_counts, decode_cell_counts>("CellCounts");
}

template <>
const DataType& data_type<Templates>() {
    return stored_type<Templates, encode_templates, decode_templates>("Templates");
}

template <>
const DataType& data_type<Detections>() {
    return stored_type<Detections, encode_detections, decode_detections>("Detections");
}

template <>
const DataType& data_type<Discriminability>() {
    return stored_type<Discriminability, encode_discriminability, decode_discriminability>("Discriminability");
}

template <>
const DataType& data_type<search::TrialRecord>() {
    return stored_type<search::TrialRecord, search::encode_trial, search::decode_trial>("SearchTrial");
}

}  // namespace chromasweep::pipeline

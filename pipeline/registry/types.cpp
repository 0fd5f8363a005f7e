#include "pipeline/registry/types.hpp"

#include <stdexcept>

namespace chromasweep::pipeline {

template <>
const DataType& data_type<LabelledImage>() {
    static const DataType t = stored_type<LabelledImage, encode_labelled_image, decode_labelled_image>("LabelledImage");
    return t;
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
    static const DataType t = stored_type<CellCounts, encode_cell_counts, decode_cell_counts>("CellCounts");
    return t;
}

template <>
const DataType& data_type<Templates>() {
    static const DataType t = stored_type<Templates, encode_templates, decode_templates>("Templates");
    return t;
}

template <>
const DataType& data_type<Detections>() {
    static const DataType t = stored_type<Detections, encode_detections, decode_detections>("Detections");
    return t;
}

template <>
const DataType& data_type<Discriminability>() {
    static const DataType t = stored_type<Discriminability, encode_discriminability, decode_discriminability>("Discriminability");
    return t;
}

template <>
const DataType& data_type<search::TrialRecord>() {
    static const DataType t = stored_type<search::TrialRecord, search::encode_trial, search::decode_trial>("SearchTrial");
    return t;
}

}  // namespace chromasweep::pipeline

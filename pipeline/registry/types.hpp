// The types that travel between chromasweep's stages, as the engine knows
// them (pipeline::data_type<T>(): a name and the codec to and from the
// cache). Every declaration file includes this before it declares a stage.
#pragma once

#include "pipeline/declare.hpp"
#include "stages/backproject.hpp"
#include "stages/cluster.hpp"
#include "stages/convert.hpp"
#include "stages/image.hpp"
#include "stages/search/search.hpp"
#include "stages/templates.hpp"

namespace chromasweep::pipeline {

template <>
const DataType& data_type<LabelledImage>();
// Never stored: a view, rebuilt when a consumer needs it.
template <>
const DataType& data_type<NormalisedImage>();
template <>
const DataType& data_type<CellCounts>();
template <>
const DataType& data_type<Templates>();
template <>
const DataType& data_type<Detections>();
template <>
const DataType& data_type<Discriminability>();
template <>
const DataType& data_type<search::TrialRecord>();

}  // namespace chromasweep::pipeline

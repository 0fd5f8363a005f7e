// Declaring a stage: one typed list of what it takes, what it gives and what
// it stores, from which the engine's StageDef is generated.
//
//   pipeline::StageDef cluster_stage() {
//       pipeline::Declaration<ClusterParams, Discriminability, CellCounts> d("cluster", "2", "EM clustering ...");
//       d.param("clusters", &ClusterParams::clusters, 0, {0, 255}, "mixture components; 0: one per group present");
//       d.flag("background", &ClusterParams::background, false, "cluster background pixels too");
//       d.run([](const ClusterParams& p, const CellCounts& c) { return discriminability(cell_features(c, p.background), p); });
//       d.results("cluster_scores").column("silhouette_em", &Discriminability::silhouette_em);
//       d.view("discriminability", "SELECT ... FROM cluster_scores_by_experiment ...");
//       return d.build();
//   }
//
// A parameter is named once and bound to its field: the spec the manifest is
// validated against (and `chromasweep stages`, the JSON Schema, command-line
// options that mirror it) and the parse from the validated JSON into P come
// from that one line. A result column is named once and bound to its field
// (or a function of the row): the table's column and the cell of every row
// come from that one line, and rows are written by column name.
//
// The types a stage takes and gives travel between stages as Values of a
// DataType: data_type<T>() names it and says how it goes to and from the
// cache. It is specialised once for every such type, where the application
// declares its types (pipeline/registry/types.hpp).
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include "pipeline/stage.hpp"

namespace chromasweep::pipeline {

template <class T>
const DataType& data_type();

// The DataType of T from its codec, bytes Encode(const T&) and T Decode(bytes),
// made once: what a data_type<T>() specialisation returns.
template <class T, std::vector<std::uint8_t> (*Encode)(const T&), T (*Decode)(std::span<const std::uint8_t>)>
const DataType& stored_type(const char* name) {
    static const DataType t{name, [](const void* p) { return Encode(*static_cast<const T*>(p)); },
                            [](std::span<const std::uint8_t> b) -> std::shared_ptr<const void> { return std::make_shared<const T>(Decode(b)); }};
    return t;
}

// An Int or Double parameter's closed interval.
struct Range {
    double min = -1e300, max = 1e300;
};

// The default of a parameter the manifest must give.
struct Required {};
inline constexpr Required required{};

// A parameter's default value, or `required`.
template <class T>
struct Default {
    std::optional<T> value;
    Default(Required) {}
    template <class U>
        requires std::is_convertible_v<U, T>
    Default(U v) : value(static_cast<T>(v)) {}
};

// A field inside a field, for parameters of nested structs:
// nested(&TrialParams::office, &OfficeParams::seed).
template <class A, class B, class C>
auto nested(B A::*outer, C B::*inner) {
    return [outer, inner](A& a) -> C& { return (a.*outer).*inner; };
}

// The parameters of a stage that takes none.
struct NoParams {};

namespace detail {

template <class P, class F>
using field_t = std::remove_cvref_t<std::invoke_result_t<F, P&>>;

template <class T>
constexpr bool is_text = std::is_convertible_v<const T&, std::string_view>;

template <class T>
const char* sql_type() {
    if constexpr (std::is_integral_v<T> || std::is_same_v<T, bool>) return "INTEGER";
    else if constexpr (std::is_floating_point_v<T>) return "REAL";
    else {
        static_assert(is_text<T>, "a result column holds an integer, a number or text");
        return "TEXT";
    }
}

template <class T>
Cell to_cell(const T& v) {
    if constexpr (std::is_integral_v<T>) return static_cast<std::int64_t>(v);
    else if constexpr (std::is_floating_point_v<T>) return static_cast<double>(v);
    else return std::string(std::string_view(v));
}

}  // namespace detail

// The columns of a result table whose rows are Rows: each declared once,
// bound to a field of the row or to a function of it.
template <class Row>
class Columns {
public:
    template <class F>
    Columns& column(std::string name, F field) {
        using T = std::remove_cvref_t<std::invoke_result_t<const F&, const Row&>>;
        columns_.push_back({std::move(name), detail::sql_type<T>()});
        cells_.push_back([field = std::move(field)](const Row& r) { return detail::to_cell<T>(std::invoke(field, r)); });
        return *this;
    }
    // A column that also tells a job's rows apart (the table is keyed, and
    // stored in order, by job_key and these): a table of many rows a job
    // needs one or more.
    template <class F>
    Columns& key(std::string name, F field) {
        keys_.push_back(name);
        return column(std::move(name), std::move(field));
    }
    // A column whose value is the same in every row of a job: stored once a
    // job, the rows numbered (db/result_storage.hpp); read as any other.
    template <class F>
    Columns& job_column(std::string name, F field) {
        per_job_.push_back(name);
        return column(std::move(name), std::move(field));
    }
    const std::vector<db::ResultColumn>& columns() const { return columns_; }
    const std::vector<std::string>& keys() const { return keys_; }
    const std::vector<std::string>& per_job() const { return per_job_; }
    db::Row row(const Row& r) const {
        db::Row out;
        out.reserve(cells_.size());
        for (const auto& c : cells_) out.push_back(c(r));
        return out;
    }

private:
    std::vector<db::ResultColumn> columns_;
    std::vector<std::string> keys_, per_job_;
    std::vector<std::function<Cell(const Row&)>> cells_;
};

// A stage whose typed parameters are P, whose result is an Out and whose
// inputs are In..., in order.
template <class P, class Out, class... In>
class Declaration {
public:
    Declaration(std::string name, std::string version, std::string doc) {
        def_.name = std::move(name);
        def_.version = std::move(version);
        def_.doc = std::move(doc);
        def_.inputs = {&data_type<In>()...};
        def_.output = &data_type<Out>();
    }

    // An integer or number parameter in [range.min, range.max] (Int for an
    // integral field, Double for a floating one).
    template <class F>
        requires(std::is_arithmetic_v<detail::field_t<P, F>> && !std::is_same_v<detail::field_t<P, F>, bool>)
    Declaration& param(std::string name, F field, Default<detail::field_t<P, F>> def, Range range, std::string doc) {
        using T = detail::field_t<P, F>;
        add({name, std::is_integral_v<T> ? ParamType::Int : ParamType::Double, def.value ? Json(*def.value) : Json(), range.min, range.max, {},
             false, std::move(doc), false, {}, {}},
            [field](const Json& j, P& p) {
                if constexpr (std::is_integral_v<T>) std::invoke(field, p) = static_cast<T>(j.get<std::int64_t>());
                else std::invoke(field, p) = static_cast<T>(j.get<double>());
            });
        return *this;
    }

    // true or false.
    template <class F>
        requires std::is_same_v<detail::field_t<P, F>, bool>
    Declaration& flag(std::string name, F field, bool def, std::string doc) {
        add({name, ParamType::Bool, def, 0, 0, {}, false, std::move(doc), false, {}, {}}, [field](const Json& j, P& p) { std::invoke(field, p) = j.get<bool>(); });
        return *this;
    }

    // A string, into a string field.
    template <class F>
        requires std::is_assignable_v<detail::field_t<P, F>&, std::string>
    Declaration& text(std::string name, F field, Default<std::string> def, std::string doc) {
        return text(std::move(name), field, [](const std::string& s) { return s; }, std::move(def), std::move(doc));
    }

    // A string, converted into its field by convert; what convert throws as
    // std::invalid_argument is the parameter's error in the manifest.
    template <class F, class Convert>
    Declaration& text(std::string name, F field, Convert convert, Default<std::string> def, std::string doc) {
        add({name, ParamType::String, def.value ? Json(*def.value) : Json(), 0, 0, {}, false, std::move(doc), false, {}, {}},
            [name, field, convert](const Json& j, P& p) {
                try {
                    std::invoke(field, p) = convert(j.get<std::string>());
                } catch (const std::invalid_argument& e) {
                    throw ParamError(name, e.what());
                }
            });
        return *this;
    }

    // A source file the job reads (its content joins the job's key); the
    // manifest gives it, relative to the manifest's folder or absolute.
    template <class F>
    Declaration& path(std::string name, F field, std::string doc) {
        add({name, ParamType::Path, Json(), 0, 0, {}, false, std::move(doc), false, {}, {}},
            [field](const Json& j, P& p) { std::invoke(field, p) = j.get<std::string>(); });
        return *this;
    }

    // A source file the job may read: "" (the default) for none. Not given,
    // it leaves the key as it was before the parameter existed.
    template <class F>
    Declaration& optional_path(std::string name, F field, std::string doc) {
        add({name, ParamType::Path, Json(""), 0, 0, {}, false, std::move(doc), false, {}, {}, true},
            [field](const Json& j, P& p) { std::invoke(field, p) = j.get<std::string>(); });
        return *this;
    }

    // One of several words, each standing for a value of the field.
    template <class F>
    Declaration& choice(std::string name, F field, std::vector<std::pair<std::string, detail::field_t<P, F>>> options, Default<std::string> def,
                        std::string doc, bool case_insensitive = false) {
        std::vector<std::string> words;
        for (const auto& [w, _] : options) words.push_back(w);
        add({name, ParamType::Choice, def.value ? Json(*def.value) : Json(), 0, 0, words, case_insensitive, std::move(doc), false, {}, {}},
            [name, field, options](const Json& j, P& p) {
                const std::string word = j.get<std::string>();  // canonical: validated against the words
                for (const auto& [w, v] : options)
                    if (w == word) {
                        std::invoke(field, p) = v;
                        return;
                    }
                throw std::logic_error("parameter '" + name + "' was validated as '" + word + "', which is none of its choices");
            });
        return *this;
    }

    // Marks the parameter declared last as a convention (ParamSpec::convention):
    // `study` is its value under the study's conventions; `applies`, given
    // the node's parameters, whether it can change the result.
    Declaration& convention(Json study, std::function<bool(const Json& params)> applies = {}) {
        if (def_.params.empty()) throw std::logic_error("stage " + def_.name + ": convention() follows the parameter it marks");
        ParamSpec& p = def_.params.back();
        if (p.default_value.is_null()) throw std::logic_error("stage " + def_.name + ": convention '" + p.name + "' needs a default");
        p.convention = true;
        p.study_value = std::move(study);
        p.convention_applies = std::move(applies);
        return *this;
    }

    // Marks the parameter declared last as added after results were stored
    // (ParamSpec::omit_default): at its default it leaves keys as they were.
    Declaration& omit_at_default() {
        if (def_.params.empty() || def_.params.back().default_value.is_null())
            throw std::logic_error("stage " + def_.name + ": omit_at_default() must follow a parameter with a default");
        def_.params.back().omit_default = true;
        return *this;
    }

    // Marks the parameter declared last as a placement (ParamSpec::placement):
    // it places a job, never changes its result, and is never in the key.
    Declaration& placement() {
        if (def_.params.empty() || def_.params.back().default_value.is_null())
            throw std::logic_error("stage " + def_.name + ": placement() must follow a parameter with a default");
        def_.params.back().placement = true;
        return *this;
    }

    // A change to the stage that alters the results of the jobs `applies`
    // holds for, and no others (StageDef::revisions).
    Declaration& revision(std::string tag, std::function<bool(const Json& params)> applies) {
        def_.revisions.push_back({std::move(tag), std::move(applies)});
        return *this;
    }

    // A check of the parameters together, after each was read; throws
    // ParamError naming the parameter to point at.
    Declaration& check(std::function<void(const P&)> f) {
        checks_.push_back(std::move(f));
        return *this;
    }

    // Files a job reads besides its path parameters (StageDef::key_files).
    Declaration& key_files(std::function<std::vector<std::string>(const P&)> f) {
        def_.key_files = [f = std::move(f)](const std::any& a) { return f(std::any_cast<const P&>(a)); };
        return *this;
    }

    // Marks the Path parameter declared last as read in part
    // (ParamSpec::read_in_part); key_text says what of it a job reads.
    Declaration& read_in_part() {
        if (def_.params.empty() || def_.params.back().type != ParamType::Path)
            throw std::logic_error("stage " + def_.name + ": read_in_part() must follow a path parameter");
        def_.params.back().read_in_part = true;
        return *this;
    }

    // What a job reads of its read-in-part files (StageDef::key_text).
    Declaration& key_text(std::function<std::string(const P&)> f) {
        def_.key_text = [f = std::move(f)](const std::any& a) { return f(std::any_cast<const P&>(a)); };
        return *this;
    }

    // Results ranked unit by unit: nodes may join each other's rankings (rank_with).
    Declaration& ranked() {
        def_.ranked = true;
        return *this;
    }

    // Jobs equal in these parameters run one after another (StageDef::run_together).
    Declaration& run_together(std::vector<std::string> params) {
        for (const auto& name : params)
            if (!def_.param(name))
                throw std::logic_error("stage " + def_.name + ": run_together names '" + name + "', which is not one of its parameters");
        def_.run_together = std::move(params);
        return *this;
    }

    // Drops the stage's memo once a run has none of its jobs left (StageDef::release).
    Declaration& release(std::function<void()> f) {
        def_.release = std::move(f);
        return *this;
    }

    // A view: never stored, rebuilt from its inputs when a consumer needs it.
    Declaration& not_stored() {
        def_.persist = false;
        return *this;
    }

    // The stage's function: Out f(const P&, const In&...), or with
    // std::shared_ptr<const In>... to keep an input alive in the output.
    template <class F>
    Declaration& run(F f) {
        def_.run = [f = std::move(f), name = def_.name](const std::any& a, std::span<const Value> in, const JobContext&) -> Value {
            if (in.size() != sizeof...(In))
                throw std::logic_error("stage " + name + " takes " + std::to_string(sizeof...(In)) + " inputs, got " + std::to_string(in.size()));
            return call(f, std::any_cast<const P&>(a), in, std::index_sequence_for<In...>{});
        };
        return *this;
    }

    // The stage's function for a list of inputs of its one input type (a
    // gathered input, or several input nodes): Out f(const P&, const
    // std::vector<const In*>&), the list in the job's input order.
    template <class F>
    Declaration& run_list(F f) {
        static_assert(sizeof...(In) == 1, "a stage that takes a list declares one input type");
        def_.variadic_inputs = true;
        def_.run = [f = std::move(f), name = def_.name](const std::any& a, std::span<const Value> in, const JobContext&) -> Value {
            using T = std::tuple_element_t<0, std::tuple<In...>>;
            if (in.empty()) throw std::logic_error("stage " + name + " takes one or more inputs, got none");
            std::vector<const T*> items;
            items.reserve(in.size());
            for (const Value& v : in) items.push_back(&v.as<T>());
            return make_value<Out>(f(std::any_cast<const P&>(a), items), data_type<Out>());
        };
        return *this;
    }

    // The result table, one row a job: the result itself.
    Columns<Out>& results(std::string table, std::string version = "1") {
        auto columns = std::make_shared<Columns<Out>>();
        table_ = Table{std::move(table), std::move(version), [columns] { return columns->columns(); }, [columns] { return columns->keys(); },
                       [columns] { return columns->per_job(); }, [columns](const Value& v) { return std::vector<Row>{columns->row(v.as<Out>())}; },
                       false};
        return *columns;
    }

    // The result table, any number of rows a job: rows(result) -> a range of
    // R, told apart by the columns declared with Columns::key.
    template <class R, class F>
    Columns<R>& results(std::string table, F rows, std::string version = "1") {
        auto columns = std::make_shared<Columns<R>>();
        table_ = Table{std::move(table),
                       std::move(version),
                       [columns] { return columns->columns(); },
                       [columns] { return columns->keys(); },
                       [columns] { return columns->per_job(); },
                       [columns, rows = std::move(rows)](const Value& v) {
                           std::vector<Row> out;
                           for (const R& r : rows(v.as<Out>())) out.push_back(columns->row(r));
                           return out;
                       },
                       true};
        return *columns;
    }

    // A view over the result table (as <table>_by_experiment, with
    // experiment, node and coordinates) or over views declared before it.
    Declaration& view(std::string name, std::string select) {
        views_.emplace_back(std::move(name), std::move(select));
        return *this;
    }

    StageDef build() const {
        if (!def_.run) throw std::logic_error("stage " + def_.name + " declares no run function");
        if (!views_.empty() && !table_) throw std::logic_error("stage " + def_.name + " declares views and no result table");
        StageDef d = def_;
        d.parse = [setters = setters_, checks = checks_](const Json& j) -> std::any {
            P p{};
            for (const auto& [name, set] : setters) set(j.at(name), p);
            for (const auto& c : checks) c(p);
            return p;
        };
        if (table_) {
            ResultTable t;
            t.spec.name = table_->name;
            t.spec.version = table_->version;
            t.spec.columns = table_->columns();
            t.spec.key = table_->keys();
            t.spec.per_job = table_->per_job();
            if (!t.spec.per_job.empty() && !table_->many_rows)
                throw std::logic_error("stage " + def_.name + ": table " + t.spec.name + " has one row a job and columns held once a job");
            if (table_->many_rows && t.spec.key.empty())
                throw std::logic_error("stage " + def_.name + ": table " + t.spec.name + " has many rows a job and no key column to tell them apart");
            t.spec.views = views_;
            t.rows = table_->rows;
            d.results = std::move(t);
        }
        return d;
    }

private:
    struct Table {
        std::string name, version;
        std::function<std::vector<db::ResultColumn>()> columns;
        std::function<std::vector<std::string>()> keys, per_job;
        std::function<std::vector<Row>(const Value&)> rows;
        bool many_rows = false;
    };

    void add(ParamSpec spec, std::function<void(const Json&, P&)> set) {
        for (const auto& p : def_.params)
            if (p.name == spec.name) throw std::logic_error("stage " + def_.name + " declares parameter '" + spec.name + "' twice");
        setters_.emplace_back(spec.name, std::move(set));
        def_.params.push_back(std::move(spec));
    }

    template <class F, std::size_t... I>
    static Value call(const F& f, const P& p, std::span<const Value> in, std::index_sequence<I...>) {
        if constexpr (std::is_invocable_v<const F&, const P&, std::shared_ptr<const In>...>)
            return make_value<Out>(f(p, std::static_pointer_cast<const In>(in[I].data)...), data_type<Out>());
        else
            return make_value<Out>(f(p, in[I].template as<In>()...), data_type<Out>());
    }

    StageDef def_;
    std::vector<std::pair<std::string, std::function<void(const Json&, P&)>>> setters_;
    std::vector<std::function<void(const P&)>> checks_;
    std::optional<Table> table_;
    std::vector<db::ViewDef> views_;
};

}  // namespace chromasweep::pipeline

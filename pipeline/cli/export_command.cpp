#include "pipeline/cli/export_command.hpp"

#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "db/sqlite.hpp"
#include "pipeline/cli/table_output.hpp"

namespace fs = std::filesystem;

namespace chromasweep::cli {

std::vector<std::string> run_export(const ExportArgs& a) {
    if (a.format != "csv" && a.format != "json") throw std::invalid_argument("--format: unknown format '" + a.format + "' (known: csv, json)");
    db::OpenOptions ro;
    ro.read_only = true;
    db::Database d(a.db, ro);
    std::vector<std::string> views;
    {
        // Every view but a result table's own (the numbered detections read
        // as a table): its rows are exported in <table>_by_experiment.
        const bool has_meta = db::query_int(d, "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = 'meta'").value_or(0) > 0;
        db::Statement st(d, std::string("SELECT name FROM sqlite_master WHERE type='view'") +
                                (has_meta ? " AND name NOT IN (SELECT substr(key, 14) FROM meta WHERE substr(key, 1, 13) = 'result_table:')" : "") +
                                " ORDER BY name");
        while (st.step()) views.push_back(st.column_text(0));
    }
    std::error_code ec;
    fs::create_directories(a.out, ec);
    if (ec || !fs::is_directory(a.out)) throw std::runtime_error(a.out + ": cannot create the export directory" + (ec ? " (" + ec.message() + ")" : ""));
    std::vector<std::string> written;
    for (const std::string& v : views) {
        const fs::path file = fs::path(a.out) / (v + "." + a.format), part = fs::path(a.out) / (v + "." + a.format + ".part");
        {
            std::ofstream f(part, std::ios::binary);
            if (!f) throw std::runtime_error(part.string() + ": cannot write");
            db::Statement st(d, "SELECT * FROM \"" + v + "\"");
            write_rows(st, a.format, f);
            f.close();
            if (!f) throw std::runtime_error(part.string() + ": cannot write");
        }
        fs::rename(part, file, ec);
        if (ec) throw std::runtime_error(file.string() + ": cannot write (" + ec.message() + ")");
        written.push_back(file.string());
    }
    return written;
}

}  // namespace chromasweep::cli

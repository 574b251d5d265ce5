// The XDMF sidecar that RunOutput::finish() writes beside run.h5 (ParaView
// opens the frames through it): structure, order, relative paths, escaping.
#include "io/run_output_fixtures.hpp"
#include "shearcell/core/error.hpp"
#include "shearcell/io/hdf5_file.hpp"
#include "shearcell/io/run_output.hpp"
#include "support/messages.hpp"
#include "support/tolerance.hpp"

#include <catch2/catch.hpp>

#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace fs = std::filesystem;
using shearcell::InputError;
using shearcell::h5::File;
namespace h5 = shearcell::h5;

namespace {

using shearcell::test::scrambled_grains;
using shearcell::test::small_info;
using shearcell::test::input_error;

// Just enough XML to check the XDMF sidecar: a prolog, comments, elements with
// double-quoted attributes, character data and the five predefined entities.
// Anything else (a mismatched or unclosed tag, a stray '<' or '&') throws.
struct XmlElement {
    std::string name;
    std::map<std::string, std::string> attrs;
    std::string text;  // character data directly inside, entities decoded
    std::vector<XmlElement> children;

    [[nodiscard]] std::vector<const XmlElement*> all(const std::string& child) const {
        std::vector<const XmlElement*> out;
        for (const auto& c : children)
            if (c.name == child) out.push_back(&c);
        return out;
    }
    [[nodiscard]] const XmlElement& one(const std::string& child) const {
        const auto found = all(child);
        if (found.size() != 1)
            throw std::runtime_error("<" + name + "> has " + std::to_string(found.size()) + " <" + child + ">");
        return *found.front();
    }
    [[nodiscard]] std::string attr(const std::string& key) const {
        const auto it = attrs.find(key);
        if (it == attrs.end()) throw std::runtime_error("<" + name + "> has no attribute " + key);
        return it->second;
    }
};

class XmlParser {
public:
    explicit XmlParser(std::string text) : s_(std::move(text)) {}

    XmlElement document() {
        if (s_.compare(0, 5, "<?xml") == 0) skip_past("?>");
        misc();
        XmlElement root = element();
        misc();
        if (i_ != s_.size()) fail("content after the root element");
        return root;
    }

private:
    [[noreturn]] void fail(const std::string& what) const {
        throw std::runtime_error("XML: " + what + " at offset " + std::to_string(i_));
    }
    void skip_past(const std::string& end) {
        const auto at = s_.find(end, i_);
        if (at == std::string::npos) fail("unterminated '" + end + "'");
        i_ = at + end.size();
    }
    void space() {
        while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
    }
    void misc() {  // whitespace and comments between elements
        for (;;) {
            space();
            if (s_.compare(i_, 4, "<!--") != 0) return;
            skip_past("-->");
        }
    }
    std::string name() {
        const std::size_t start = i_;
        while (i_ < s_.size() && (std::isalnum(static_cast<unsigned char>(s_[i_])) || s_[i_] == '_' ||
                                  s_[i_] == ':' || s_[i_] == '-' || s_[i_] == '.'))
            ++i_;
        if (i_ == start) fail("expected a name");
        return s_.substr(start, i_ - start);
    }
    std::string decode(const std::string& raw) const {
        static const std::map<std::string, char> entities{
            {"amp", '&'}, {"lt", '<'}, {"gt", '>'}, {"quot", '"'}, {"apos", '\''}};
        std::string out;
        for (std::size_t k = 0; k < raw.size(); ++k) {
            if (raw[k] == '<') fail("'<' in character data");
            if (raw[k] != '&') {
                out += raw[k];
                continue;
            }
            const auto semi = raw.find(';', k);
            const auto it = semi == std::string::npos ? entities.end() : entities.find(raw.substr(k + 1, semi - k - 1));
            if (it == entities.end()) fail("bad entity in '" + raw + "'");
            out += it->second;
            k = semi;
        }
        return out;
    }
    XmlElement element() {
        if (i_ >= s_.size() || s_[i_] != '<') fail("expected '<'");
        ++i_;
        XmlElement e;
        e.name = name();
        for (;;) {
            space();
            if (s_.compare(i_, 2, "/>") == 0) {
                i_ += 2;
                return e;
            }
            if (i_ < s_.size() && s_[i_] == '>') {
                ++i_;
                break;
            }
            const std::string key = name();
            space();
            if (i_ + 1 >= s_.size() || s_[i_] != '=' || s_[i_ + 1] != '"') fail("expected =\" after " + key);
            i_ += 2;
            const auto close = s_.find('"', i_);
            if (close == std::string::npos) fail("unterminated attribute " + key);
            if (!e.attrs.emplace(key, decode(s_.substr(i_, close - i_))).second) fail("attribute twice: " + key);
            i_ = close + 1;
        }
        for (;;) {
            const auto lt = s_.find('<', i_);
            if (lt == std::string::npos) fail("<" + e.name + "> is never closed");
            e.text += decode(s_.substr(i_, lt - i_));
            i_ = lt;
            if (s_.compare(i_, 4, "<!--") == 0) {
                skip_past("-->");
            } else if (s_.compare(i_, 2, "</") == 0) {
                i_ += 2;
                if (name() != e.name) fail("</...> does not match <" + e.name + ">");
                space();
                if (i_ >= s_.size() || s_[i_] != '>') fail("expected '>'");
                ++i_;
                return e;
            } else {
                e.children.push_back(element());
            }
        }
    }

    std::string s_;
    std::size_t i_ = 0;
};

std::string trimmed(const std::string& s) {
    const auto b = s.find_first_not_of(" \t\r\n");
    if (b == std::string::npos) return "";
    return s.substr(b, s.find_last_not_of(" \t\r\n") - b + 1);
}

}  // namespace

TEST_CASE("The structural XML check rejects malformed documents", "[io][hdf5]") {
    CHECK(XmlParser("<?xml version=\"1.0\"?>\n<a x=\"1 &amp; 2\"><b/><!-- c --><c>t&lt;</c></a>\n")
              .document()
              .one("c")
              .text == "t<");
    CHECK_THROWS(XmlParser("<a><b></a></b>").document());
    CHECK_THROWS(XmlParser("<a><b></b>").document());
    CHECK_THROWS(XmlParser("<a>x & y</a>").document());
    CHECK_THROWS(XmlParser("<a x=\"<\"/>").document());
    CHECK_THROWS(XmlParser("<a/><b/>").document());
}

TEST_CASE("RunOutput writes an XDMF sidecar listing the frames in step order", "[io][hdf5]") {
    const fs::path dir = shearcell::test::scratch_dir("run_output_xdmf");
    shearcell::Grains original;
    const shearcell::Grains five = scrambled_grains(original);
    shearcell::Grains three;
    three.resize(3);
    shearcell::Box box;
    box.lo = {0.0, 0.0, 0.0};
    box.hi = {1.0, 1.0, 1.0};
    const std::string odd = "odd & <\"name\"> 'x' :";  // XML-special, and a ':' after the file's one

    {
        shearcell::RunOutput out(dir, small_info(), false);
        CHECK(out.xdmf_path() == dir / "run.xdmf");
        // Written out of step order.
        out.write_frame("later", five, box, 200, 0.02);
        out.write_frame("early", three, box, 100, 1e-5);
        out.write_frame(odd, five, box, 150, 1.0 / 3.0);
        CHECK(input_error([&] { out.write_frame("bad\nname", three, box, 300, 0.03); })
                  .find("control character") != std::string::npos);
        CHECK_FALSE(fs::exists(dir / "run.xdmf"));  // only at finish
        out.finish("completed");
    }
    REQUIRE(fs::exists(dir / "run.xdmf"));
    CHECK_FALSE(fs::exists(dir / "run.xdmf.tmp"));
    const std::string text = shearcell::test::file_bytes(dir / "run.xdmf");
    CHECK(text.find(dir.string()) == std::string::npos);  // relative paths only

    XmlElement doc;
    REQUIRE_NOTHROW(doc = XmlParser(text).document());
    CHECK(doc.name == "Xdmf");
    CHECK(doc.attr("Version") == "3.0");
    const XmlElement& series = doc.one("Domain").one("Grid");
    CHECK(series.attr("GridType") == "Collection");
    CHECK(series.attr("CollectionType") == "Temporal");
    const auto grids = series.all("Grid");
    REQUIRE(grids.size() == 3);

    struct Expected {
        std::string name;
        double time;
        std::size_t n;
    };
    const std::vector<Expected> expected{{"early", 1e-5, 3}, {odd, 1.0 / 3.0, 5}, {"later", 0.02, 5}};
    File h5(dir / "run.h5", File::Mode::read_only);
    const auto check_item = [&](const XmlElement& item, const std::string& frame, const std::string& dataset,
                                const std::string& number_type, const std::string& precision,
                                const std::vector<std::size_t>& shape) {
        INFO(frame << "/" << dataset);
        CHECK(item.name == "DataItem");
        CHECK(item.attr("Format") == "HDF");
        CHECK(item.attr("NumberType") == number_type);
        CHECK(item.attr("Precision") == precision);
        std::string dims;
        for (const auto d : shape) dims += (dims.empty() ? "" : " ") + std::to_string(d);
        CHECK(item.attr("Dimensions") == dims);
        CHECK(trimmed(item.text) == "run.h5:/frames/" + frame + "/" + dataset);
        // And it really is there, with that shape.
        CHECK(h5.root().open_group("frames/" + frame).shape(dataset) == shape);
    };
    for (std::size_t k = 0; k < grids.size(); ++k) {
        const XmlElement& g = *grids[k];
        const Expected& e = expected[k];
        INFO("frame " << e.name);
        CHECK(g.attr("Name") == e.name);
        CHECK(g.attr("GridType") == "Uniform");
        CHECK(std::stod(g.one("Time").attr("Value")) == e.time);  // round-trips exactly
        const XmlElement& topo = g.one("Topology");
        CHECK(topo.attr("TopologyType") == "Polyvertex");
        CHECK(topo.attr("NumberOfElements") == std::to_string(e.n));
        const XmlElement& geo = g.one("Geometry");
        CHECK(geo.attr("GeometryType") == "XYZ");
        check_item(geo.one("DataItem"), e.name, "position", "Float", "8", {e.n, 3});

        std::map<std::string, const XmlElement*> attrs;
        for (const XmlElement* a : g.all("Attribute")) attrs[a->attr("Name")] = a;
        REQUIRE(attrs.size() == 4);
        for (const std::string a : {"velocity", "role", "id", "type"}) REQUIRE(attrs.count(a) == 1);
        CHECK(attrs["velocity"]->attr("AttributeType") == "Vector");
        for (const auto& [a, el] : attrs) {
            CHECK(el->attr("Center") == "Node");
            if (a != "velocity") CHECK(el->attr("AttributeType") == "Scalar");
        }
        check_item(attrs["velocity"]->one("DataItem"), e.name, "velocity", "Float", "8", {e.n, 3});
        check_item(attrs["role"]->one("DataItem"), e.name, "role", "UChar", "1", {e.n});
        check_item(attrs["id"]->one("DataItem"), e.name, "id", "Int", "8", {e.n});
        check_item(attrs["type"]->one("DataItem"), e.name, "type", "Int", "8", {e.n});
    }
}

TEST_CASE("RunOutput writes no XDMF sidecar for a run without frames", "[io][hdf5]") {
    const fs::path dir = shearcell::test::scratch_dir("run_output_xdmf_none");
    {
        shearcell::RunOutput out(dir, small_info(), false);
        out.append_row({1.0, 2.0, 3.0});
        out.finish("failed: blew up before the first frame");
    }
    CHECK(fs::exists(dir / "run.h5"));
    CHECK_FALSE(fs::exists(dir / "run.xdmf"));
    CHECK_FALSE(fs::exists(dir / "run.xdmf.tmp"));
}

TEST_CASE("The XDMF sidecar has one grid per state, each with the grains' radius", "[io][hdf5]") {
    // The final frame of a run is often the last cycle's state again: two
    // grids at one time would leave ParaView's last time step empty.
    const fs::path dir = shearcell::test::scratch_dir("run_output_xdmf_radius");
    shearcell::Grains original;
    const shearcell::Grains five = scrambled_grains(original);
    shearcell::Box box;
    box.lo = {0.0, 0.0, 0.0};
    box.hi = {1.0, 1.0, 1.0};
    {
        shearcell::RunOutputInfo info = small_info();
        info.diameter = 3e-3;
        shearcell::RunOutput out(dir, info, false);
        out.write_frame("cycle_1", five, box, 100, 0.01);
        out.write_frame("cycle_2", five, box, 200, 0.02);
        out.write_frame("final", five, box, 200, 0.02);
        out.finish("completed");
    }
    File h5(dir / "run.h5", File::Mode::read_only);
    CHECK(h5.root().open_group("frames").members().size() == 3);  // the file keeps every frame
    for (const std::string f : {"cycle_1", "cycle_2", "final"})
        CHECK(h5.root().open_group("frames/" + f).read_doubles("radius") == std::vector<double>(5, 1.5e-3));
    const XmlElement doc = XmlParser(shearcell::test::file_bytes(dir / "run.xdmf")).document();
    const auto grids = doc.one("Domain").one("Grid").all("Grid");
    REQUIRE(grids.size() == 2);
    CHECK(grids[0]->attr("Name") == "cycle_1");
    CHECK(grids[1]->attr("Name") == "cycle_2");
    for (const XmlElement* g : grids) {
        const XmlElement* radius = nullptr;
        for (const XmlElement* a : g->all("Attribute"))
            if (a->attr("Name") == "radius") radius = a;
        REQUIRE(radius != nullptr);
        CHECK(trimmed(radius->one("DataItem").text) == "run.h5:/frames/" + g->attr("Name") + "/radius");
    }
}

// report.html: the data block the page is built from (docs/report.md). The page itself is tested
// in a real browser (tests/browser/).
#include "keypose/report/html.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "keypose/audio/decode.hpp"
#include "keypose/demo/synth.hpp"
#include "keypose/error.hpp"
#include "keypose/report/write.hpp"
#include "support/audio_signals.hpp"
#include "support/base64.hpp"
#include "support/test_data.hpp"

namespace keypose::report {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;
using ::testing::StartsWith;

template <typename T>
std::vector<T> typed(const nlohmann::json& j, const std::string& type) {
  const std::string s = j.get<std::string>();
  const std::string prefix = "b64:" + type + ":";
  EXPECT_THAT(s, StartsWith(prefix));
  const std::string bytes = test::unbase64(s.substr(prefix.size()));
  EXPECT_EQ(bytes.size() % sizeof(T), 0u);
  std::vector<T> out(bytes.size() / sizeof(T));
  std::memcpy(out.data(), bytes.data(), out.size() * sizeof(T));
  return out;
}

nlohmann::json data_block(const std::string& page) {
  const std::string open = "<script type=\"application/json\" id=\"keypose-data\">";
  const std::size_t a = page.find(open);
  EXPECT_NE(a, std::string::npos);
  const std::size_t b = page.find("</script>", a);
  EXPECT_NE(b, std::string::npos);
  return nlohmann::json::parse(page.substr(a + open.size(), b - a - open.size()));
}

// One demo analysis shared by the tests (with the reconstructions the player shows).
class ReportHtml : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    demo::DemoOptions d;
    d.duration_s = 20.0;
    demo::write_demo_dance((*dir_ / "dance").string(), d);
    pipeline::AnalyzeOptions o;
    o.reduce.keep_reconstructions = true;
    result_ = new pipeline::AnalyzeResult(pipeline::analyze((*dir_ / "dance").string(), o));
  }
  static void TearDownTestSuite() {
    delete result_;
    delete dir_;
  }
  static test::TempDir* dir_;
  static pipeline::AnalyzeResult* result_;
};
test::TempDir* ReportHtml::dir_ = nullptr;
pipeline::AnalyzeResult* ReportHtml::result_ = nullptr;

TEST_F(ReportHtml, OneSelfContainedPage) {
  const std::string page = report_html(*result_);
  EXPECT_THAT(page, StartsWith("<!DOCTYPE html>"));
  for (const char* placeholder : {"{{TITLE}}", "/*KEYPOSE_CSS*/", "/*KEYPOSE_PLAYER_JS*/", "/*KEYPOSE_REPORT_JS*/",
                                  "<!--KEYPOSE_DATA-->"}) {
    EXPECT_THAT(page, Not(HasSubstr(placeholder)));
  }
  EXPECT_THAT(page, HasSubstr("KeyposePlayer"));
  // Nothing fetched from elsewhere.
  for (const char* external : {"src=\"http", "href=\"http", "src=\"//", "@import", "url(http"}) {
    EXPECT_THAT(page, Not(HasSubstr(external))) << external;
  }
  const nlohmann::json d = data_block(page);
  EXPECT_EQ(d["schema"], "keypose-report/1");
  EXPECT_EQ(d["title"], "dance");
  EXPECT_EQ(d["result"]["keyposes"].size(), result_->keyposes.keyposes.size());
}

TEST_F(ReportHtml, TimelineHoldsTheEnergiesAndMarks) {
  const nlohmann::json t = data_block(report_html(*result_))["timeline"];
  const std::size_t n = result_->clip.frames();
  EXPECT_EQ(t["frames"], n);
  const auto eg = typed<float>(t["energy_global"], "f32");
  const auto el = typed<float>(t["energy_local"], "f32");
  const auto valid = typed<std::uint8_t>(t["valid"], "u8");
  ASSERT_EQ(eg.size(), n);
  ASSERT_EQ(el.size(), n);
  ASSERT_EQ(valid.size(), n);
  for (std::size_t f = 0; f < n; ++f) {
    const double e = result_->pauses.energy_global_m_s[f];
    if (std::isnan(e)) {
      EXPECT_TRUE(std::isnan(eg[f]));
    } else {
      EXPECT_FLOAT_EQ(eg[f], static_cast<float>(e));
    }
    EXPECT_EQ(valid[f], result_->clip.valid(f) ? 1 : 0);
  }
  EXPECT_EQ(t["beats_s"].size(), result_->beats_motion_s.size());
  EXPECT_EQ(t["candidates"].size(), result_->pauses.candidates.size());
  ASSERT_EQ(t["keyposes"].size(), result_->keyposes.keyposes.size());
  EXPECT_EQ(t["keyposes"][0]["frame"], result_->keyposes.keyposes[0].frame);
}

TEST_F(ReportHtml, PlayerTracksAreWorldPositionsToTheMillimetre) {
  const nlohmann::json p = data_block(report_html(*result_))["player"];
  const motion::Clip& clip = result_->clip;
  const std::size_t n = clip.frames(), real = clip.markers();
  EXPECT_EQ(p["step"], 1u);
  EXPECT_EQ(p["frames"], n);
  // The dance folder's bones end at midpoints of two points (pelvis, shoulders): those are drawn
  // points after the real ones.
  const std::size_t points = p["points"];
  const nlohmann::json skeleton = data_block(report_html(*result_))["skeleton"];
  EXPECT_EQ(skeleton["real_points"], real);
  ASSERT_EQ(skeleton["names"].size(), points);
  ASSERT_GT(points, real);
  EXPECT_EQ(p["bones"].size(), clip.bones().size());
  for (const auto& b : p["bones"]) {
    EXPECT_LT(b[0].get<std::size_t>(), points);
    EXPECT_LT(b[1].get<std::size_t>(), points);
  }
  // Which two points each midpoint is the mean of, from the clip's bones.
  std::vector<std::array<std::size_t, 2>> mids;
  for (const auto& b : clip.bones()) {
    for (const motion::BoneEnd& e : {b.from, b.to}) {
      const std::array<std::size_t, 2> key{std::min(e.a, e.b), std::max(e.a, e.b)};
      if (e.a != e.b && std::find(mids.begin(), mids.end(), key) == mids.end()) mids.push_back(key);
    }
  }
  ASSERT_EQ(mids.size(), points - real);
  ASSERT_EQ(p["tracks"].size(), 3u);
  EXPECT_EQ(p["order"], (nlohmann::json{"keypose", "original", "uniform"}));
  const std::vector<const std::vector<double>*> expected = {
      &result_->reduction.keypose->reconstruction_m, nullptr, &result_->reduction.uniform->reconstruction_m};
  for (std::size_t t = 0; t < 3; ++t) {
    SCOPED_TRACE(p["tracks"][t]["id"].get<std::string>());
    const auto origin = typed<float>(p["tracks"][t]["origin"], "f32");
    const auto offsets = typed<std::int16_t>(p["tracks"][t]["offsets_mm"], "i16");
    ASSERT_EQ(origin.size(), n * 3);
    ASSERT_EQ(offsets.size(), n * points * 3);
    const std::span<const double> truth = expected[t] ? std::span<const double>(*expected[t]) : clip.positions_m();
    for (std::size_t i = 0; i < offsets.size(); ++i) {
      const std::size_t f = i / (points * 3), j = (i / 3) % points, k = i % 3;
      const double value = j < real ? truth[(f * real + j) * 3 + k]
                                    : 0.5 * (truth[(f * real + mids[j - real][0]) * 3 + k] +
                                             truth[(f * real + mids[j - real][1]) * 3 + k]);
      if (std::isnan(value)) {
        EXPECT_EQ(offsets[i], -32768);
        continue;
      }
      const double shown = static_cast<double>(origin[f * 3 + k]) + offsets[i] / 1000.0;
      ASSERT_NEAR(shown, value, 0.0005 + 1e-6) << "index " << i;
    }
  }
  // The reconstructions travel with the dancer: world coordinates, not pose space.
  const auto o_orig = typed<float>(p["tracks"][1]["origin"], "f32");
  const auto o_key = typed<float>(p["tracks"][0]["origin"], "f32");
  EXPECT_NEAR(o_key[(n - 1) * 3], o_orig[(n - 1) * 3], 0.2);
  EXPECT_NEAR(o_key[(n - 1) * 3 + 2], o_orig[(n - 1) * 3 + 2], 0.2);
  EXPECT_EQ(p["keyposes_s"].size(), result_->keyposes.keyposes.size());
}

TEST_F(ReportHtml, TheSongIsEmbeddedLinkedOrLeftOut) {
  HtmlOptions o;
  const nlohmann::json embedded = data_block(report_html(*result_, o))["player"]["audio"];
  // A WAV song goes in as an MP3 of itself: same rate, same length, a fraction of the size.
  const std::string src = embedded["src"];
  ASSERT_THAT(src, StartsWith("data:audio/mpeg;base64,"));
  EXPECT_EQ(embedded["embedded"], "MP3 made from the song");
  const std::string bytes = test::unbase64(src.substr(std::strlen("data:audio/mpeg;base64,")));
  const std::string song = test::read_text(result_->audio.path);
  EXPECT_LT(bytes.size(), song.size() / 4);
  test::TempDir tmp;
  const fs::path mp3 = tmp / "song.mp3";
  test::write_text(mp3, bytes);
  const audio::FileInfo wav_info = audio::probe(result_->audio.path);
  const audio::Signal decoded = audio::read_mono(mp3.string());
  EXPECT_EQ(decoded.rate_hz, wav_info.rate_hz);
  EXPECT_NEAR(static_cast<double>(decoded.samples.size()) / decoded.rate_hz,
              static_cast<double>(wav_info.frames) / wav_info.rate_hz, 0.1);
  EXPECT_DOUBLE_EQ(embedded["offset_s"].get<double>(), result_->audio.offset_s);

  // A compressed song goes in as it is, byte for byte.
  const std::string original_path = result_->audio.path;
  result_->audio.path = mp3.string();
  const nlohmann::json as_is = data_block(report_html(*result_, o))["player"]["audio"];
  result_->audio.path = original_path;
  ASSERT_THAT(as_is["src"].get<std::string>(), StartsWith("data:audio/mpeg;base64,"));
  EXPECT_EQ(as_is["embedded"], "the song file as it is");
  const std::string same =
      test::unbase64(as_is["src"].get<std::string>().substr(std::strlen("data:audio/mpeg;base64,")));
  EXPECT_TRUE(same == bytes);

  o.audio = ReportAudio::link;
  EXPECT_EQ(data_block(report_html(*result_, o))["player"]["audio"]["src"], "song.wav");
  EXPECT_EQ(linked_song_name(*result_), "song.wav");
  o.audio = ReportAudio::none;
  EXPECT_TRUE(data_block(report_html(*result_, o))["player"]["audio"].is_null());
  EXPECT_EQ(parse_report_audio("link"), ReportAudio::link);
  EXPECT_THROW(parse_report_audio("stream"), OptionError);
}

TEST_F(ReportHtml, LongCapturesAreDecimatedForDisplayOnly) {
  HtmlOptions o;
  const std::size_t n = result_->clip.frames();
  const std::size_t points = data_block(report_html(*result_))["player"]["points"];
  o.max_player_point_frames = n * points / 3;  // step 3 or 4
  o.max_latent_rows = n / 5;
  const nlohmann::json d = data_block(report_html(*result_, o));
  const std::size_t step = d["player"]["step"];
  EXPECT_GE(step, 3u);
  EXPECT_LE(d["player"]["frames"].get<std::size_t>() * points, o.max_player_point_frames + points);
  EXPECT_EQ(d["player"]["frames"], (n + step - 1) / step);
  EXPECT_DOUBLE_EQ(d["player"]["rate_hz"].get<double>(), result_->clip.rate_hz() / static_cast<double>(step));
  const auto origin = typed<float>(d["player"]["tracks"][1]["origin"], "f32");
  EXPECT_EQ(origin.size(), d["player"]["frames"].get<std::size_t>() * 3);
  const std::size_t lstep = d["latent"]["step"];
  EXPECT_GE(lstep, 5u);
  EXPECT_EQ(typed<float>(d["latent"]["keypose"], "f32").size(), d["latent"]["frames"].get<std::size_t>() * 3);
  // The analysis's own numbers are whole.
  EXPECT_EQ(typed<float>(d["timeline"]["energy_global"], "f32").size(), n);
  EXPECT_EQ(d["result"]["frames"], n);
}

TEST_F(ReportHtml, GalleryAndLatentFollowTheKeyposes) {
  const nlohmann::json d = data_block(report_html(*result_));
  const std::size_t k = result_->keyposes.keyposes.size(), points = d["player"]["points"];
  ASSERT_EQ(d["gallery"]["frames"].size(), k);
  const auto poses = typed<float>(d["gallery"]["poses"], "f32");
  ASSERT_EQ(poses.size(), k * points * 3);
  // Heading-free, root-relative: centred near the origin whatever the dancer's path.
  double cx = 0.0;
  for (std::size_t j = 0; j < points; ++j) cx += poses[j * 3];
  EXPECT_LT(std::abs(cx / static_cast<double>(points)), 0.3);
  const auto kp = typed<float>(d["latent"]["keyposes"], "f32");
  ASSERT_EQ(kp.size(), k * 3);
  const reduce::BasisResult& kb = *result_->reduction.keypose;
  const std::size_t f0 = result_->keyposes.keyposes[0].frame;
  EXPECT_FLOAT_EQ(kp[0], static_cast<float>(kb.latent[f0 * kb.dim]));
}

// The analysis of a small TRC-like motion named `source` with points `names` (4 of them) and a
// click-track song in `tmp`.
pipeline::AnalyzeResult named_points_result(const test::TempDir& tmp, const std::string& source,
                                            const std::vector<std::string>& names) {
  motion::RawMotion raw;
  raw.source = (tmp / source).string();
  raw.format = "trc";
  raw.rate_hz = 50.0;
  raw.frames = 60;
  raw.names = names;
  for (std::size_t f = 0; f < raw.frames; ++f) {
    for (std::size_t j = 0; j < 4; ++j) {
      raw.positions.push_back(0.1 * static_cast<double>(j) + 0.01 * std::sin(0.3 * static_cast<double>(f)));
      raw.positions.push_back(1.0 + 0.2 * static_cast<double>(j));
      raw.positions.push_back(0.0);
    }
  }
  const fs::path song = tmp / "song.wav";
  const auto x = test::click_track(120.0, 0.25, 3.0, 22050.0);
  test::write_sound(song, x, 1, 22050, SF_FORMAT_WAV | SF_FORMAT_PCM_16);
  pipeline::AnalyzeOptions o;
  o.prepare.detect_up_axis = false;
  o.audio_path = song.string();
  return pipeline::analyze(motion::prepare(raw, o.prepare), o);
}

TEST(ReportHtmlText, ScriptEndsInNamesCannotBreakThePage) {
  test::TempDir tmp;
  // A motion whose point names hold "</script>" and quotes.
  pipeline::AnalyzeResult r = named_points_result(
      tmp, "a<b>&\".trc", {"</script><script>alert(1)</script>", "b\"q", "c", "d"});
  // Whatever the analysis found, a result without keyposes (and so without the two bases).
  r.keyposes.keyposes.clear();
  r.reduction.keypose.reset();
  r.reduction.uniform.reset();
  HtmlOptions h;
  h.audio = ReportAudio::none;
  const std::string page = report_html(r, h);
  EXPECT_THAT(page, Not(HasSubstr("<script>alert(1)")));
  EXPECT_THAT(page, HasSubstr("<title>keypose — a&lt;b&gt;&amp;&quot;.trc</title>"));
  EXPECT_THAT(page, Not(HasSubstr("</script><script>")));
  const nlohmann::json d = data_block(page);
  EXPECT_EQ(d["skeleton"]["names"][0], "</script><script>alert(1)</script>");
  EXPECT_EQ(d["player"]["tracks"].size(), 1u) << "no keyposes: the original alone";
  EXPECT_THAT(d["player"]["note"].get<std::string>(), HasSubstr("fewer than 2 keyposes"));
  EXPECT_TRUE(d["player"]["audio"].is_null()) << "--report-audio none";
  EXPECT_TRUE(d["latent"]["keypose"].is_null());
  EXPECT_EQ(d["gallery"]["frames"].size(), 0u);
}

TEST(ReportHtmlText, NamesLikeTheSongsPlaceholderStayNames) {
  // The song's base64 is spliced into the page after the JSON is written, in place of a token;
  // a name that looks like a token (without the page's random nonce) must stay as it is.
  test::TempDir tmp;
  const std::vector<std::string> names = {"keypose-splice-0", "keypose-splice-0000000000000000-0",
                                          "c", "d"};
  const pipeline::AnalyzeResult r = named_points_result(tmp, "t.trc", names);
  const nlohmann::json d = data_block(report_html(r));
  for (std::size_t i = 0; i < names.size(); ++i) EXPECT_EQ(d["skeleton"]["names"][i], names[i]);
  const std::string src = d["player"]["audio"]["src"];
  ASSERT_THAT(src, StartsWith("data:audio/mpeg;base64,"));
  EXPECT_FALSE(test::unbase64(src.substr(std::strlen("data:audio/mpeg;base64,"))).empty());
}

TEST_F(ReportHtml, WriteAnalysisWritesTheReportAndTheSongCopy) {
  test::TempDir tmp;
  const fs::path out = tmp / "out";
  OutputOptions o;
  o.html_options.audio = ReportAudio::link;
  write_analysis(*result_, out.string(), {}, o);
  EXPECT_TRUE(fs::exists(out / "report.html"));
  EXPECT_EQ(test::read_text(out / "song.wav"), test::read_text(result_->audio.path));
  // A later run without a report removes ours (it would describe another run) and keeps the song
  // copy (a user's file could have that name).
  o.html = false;
  write_analysis(*result_, out.string(), {}, o);
  EXPECT_FALSE(fs::exists(out / "report.html"));
  EXPECT_TRUE(fs::exists(out / "song.wav"));
  EXPECT_TRUE(fs::exists(out / "result.json"));
}

}  // namespace
}  // namespace keypose::report

// Runs the matfit binary as a user would: exit codes, one-line errors, the files a fit writes.
#include <gtest/gtest.h>
#include <unistd.h>

#include <sys/wait.h>

#include <csignal>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <utility>
#include <vector>

#include "matfit/core/image.h"
#include "matfit/core/json_reader.h"
#include "test_util.h"

namespace matfit {
namespace {

struct CliRun {
    int code;
    std::string out;  // stdout and stderr together
};

// `launcher`: a command placed before the binary (mpirun ...).
CliRun run(const std::string& args, const std::string& launcher = "") {
    const std::string cmd = launcher + std::string(MATFIT_BINARY) + " " + args + " 2>&1";
    FILE* p = popen(cmd.c_str(), "r");
    std::string out;
    std::array<char, 4096> buf;
    while (std::size_t n = std::fread(buf.data(), 1, buf.size(), p)) out.append(buf.data(), n);
    const int status = pclose(p);
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

std::string read(const std::filesystem::path& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

const char* kScene = R"({
  "camera": {"type": "perspective", "eye": [0, 0, 4], "look_at": [0, 0, 0], "fov_y_deg": 35, "width": 48, "height": 40},
  "lights": [{"type": "point", "position": [3, 3, 4], "intensity": [14, 14, 14]},
             {"type": "directional", "direction": [1, 0, -1], "irradiance": [0.4, 0.4, 0.4]}],
  "shapes": [{"type": "sphere", "center": [0, 0, 0], "radius": 1}]
})";
const char* kTruth = R"({"model": "phong", "kd": [0.6, 0.3, 0.2], "ks": 0.4, "b_deg": 12})";

class Cli : public ::testing::Test {
protected:
    void SetUp() override {
        dir = testing::temp_dir();
        scene = testing::write_file(dir / "scene.json", kScene);
        truth = testing::write_file(dir / "truth.json", kTruth);
    }
    // The shipped DiLiGenT ball (docs/real-data.md): a scene of photograph `name`, and the
    // compare error of a material on a photograph.
    const std::string diligent = std::string(MATFIT_SOURCE_DIR) + "/scenes/diligent-ball";
    std::string diligent_scene(const std::string& name) const {
        const std::string s = (dir / ("scene-" + name + ".json")).string();
        EXPECT_EQ(run("import-diligent " + diligent + " --image " + name + " -o " + s).code, 0);
        return s;
    }
    double compare_error(const std::string& scn, const std::string& photo, const std::string& material) const {
        const CliRun r = run("compare " + scn + " " + photo + " --target-encoding linear --material " + material);
        EXPECT_EQ(r.code, 0) << r.out;
        return std::stod(r.out.substr(r.out.find("error ") + 6));
    }
    std::filesystem::path dir;
    std::string scene, truth;
};

}  // namespace

TEST_F(Cli, RenderThenFitWritesEveryOutput) {
    const std::string target = (dir / "t.exr").string();
    CliRun r = run("render " + scene + " --material " + truth + " -o " + target);
    ASSERT_EQ(r.code, 0) << r.out;
    const auto out = dir / "fit";
    r = run("fit " + scene + " " + target + " --model phong -o " + out.string() + " --truth " + truth +
            " --optimizer ga --generations 12 --seed 3");
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("generation 12/12"), std::string::npos) << "progress line per generation";
    EXPECT_NE(r.out.find("error %"), std::string::npos) << "summary table";
    for (const char* f :
         {"material.json", "result.json", "history.csv", "best.png", "gen_000.png", "gen_010.png", "gen_012.png"})
        EXPECT_TRUE(std::filesystem::exists(out / f)) << f;
    const Json res = Json::parse(read(out / "result.json"));
    EXPECT_EQ(res["model"], "phong");
    EXPECT_EQ(res["evaluations"], 1 + 12 * 32);
    EXPECT_EQ(res["optimizer"]["seed"], 3);
    EXPECT_EQ(res["optimizer"]["population"], 40);
    EXPECT_EQ(res["target_encoding"], "linear");
    EXPECT_EQ(res["clipped_pixels"], 0);
    EXPECT_TRUE(res["percent_error"].contains("ks"));
    EXPECT_DOUBLE_EQ(res["truth"]["kd_r"].get<double>(), 0.6);
    // history.csv: header + generations 0..12.
    std::istringstream hist(read(out / "history.csv"));
    std::string line;
    int lines = 0;
    std::getline(hist, line);
    EXPECT_EQ(line, "generation,evaluations,seconds,best_error,mean_error,kd_r,kd_g,kd_b,ks,b_deg");
    while (std::getline(hist, line)) ++lines;
    EXPECT_EQ(lines, 13);
    // The fitted material renders again.
    r = run("render " + scene + " --material " + (out / "material.json").string() + " -o " +
            (dir / "again.png").string());
    EXPECT_EQ(r.code, 0) << r.out;
}

TEST_F(Cli, DipoleSameSeedSameResultWhateverTheThreadCount) {
    const std::string mat = testing::write_file(dir / "marble.json", R"({"preset": "marble"})");
    const std::string target = (dir / "t.exr").string();
    ASSERT_EQ(run("render " + scene + " --material " + mat + " -o " + target).code, 0);
    std::string materials[2];
    for (int t = 1; t <= 2; ++t) {
        const auto out = dir / ("fit" + std::to_string(t));
        const CliRun r = run(
            "fit " + scene + " " + target + " -o " + out.string() +
            " --model dipole --population 8 --generations 3 --optimizer ga+bobyqa --max-evaluations 60 -q "
            "--no-profile --threads " +  // the search's determinism; the intervals' is CliIntervals'
            std::to_string(t));
        ASSERT_EQ(r.code, 0) << r.out;
        materials[t - 1] = read(out / "material.json");
    }
    EXPECT_EQ(materials[0], materials[1]);
}

TEST_F(Cli, EvolutionStrategiesRunDeterministicallyOnAnyThreadCount) {
    // CMA-ES and DE evaluate one candidate at a time, each over all workers (pixels in parallel,
    // summed in block order): the result must not depend on --threads.
    const std::string target = (dir / "t.exr").string();
    ASSERT_EQ(run("render " + scene + " --material " + truth + " -o " + target).code, 0);
    for (const char* opt : {"cmaes+bobyqa", "de"}) {
        std::string materials[2];
        for (int t = 1; t <= 2; ++t) {
            const auto out = dir / (std::string(opt) + std::to_string(t));
            const CliRun r = run("fit " + scene + " " + target + " -o " + out.string() + " --optimizer " + opt +
                                 " --max-evaluations 150 -q --truth " + truth + " --threads " + std::to_string(t));
            ASSERT_EQ(r.code, 0) << r.out;
            materials[t - 1] = read(out / "material.json");
            const Json res = Json::parse(read(out / "result.json"));
            EXPECT_LE(res["evaluations"].get<int>(), 150) << opt;
            EXPECT_GE(res["optimizer"]["runs"].get<int>(), 1) << opt;
        }
        EXPECT_EQ(materials[0], materials[1]) << opt;
    }
}

// A study: one row per fit (sweep, value, repeat, seed, percent errors, ...), one summary row per
// configuration; the same rows, apart from the seconds, at 1 and 2 threads.
TEST_F(Cli, StudyWritesOneRowPerFitTheSameWhateverTheThreadCount) {
    std::string rows[2];
    for (int t = 1; t <= 2; ++t) {
        const auto out = dir / ("study" + std::to_string(t));
        const CliRun r =
            run("study " + scene + " --truth " + truth + " --sweep mutation=0.2,0.8 --sweep population=6 --repeats 2" +
                " --generations 3 -o " + out.string() + " --threads " + std::to_string(t));
        ASSERT_EQ(r.code, 0) << r.out;
        std::istringstream csv(read(out / "study.csv"));
        std::string line;
        std::getline(csv, line);
        EXPECT_EQ(line.rfind("sweep,value,repeat,seed,kd_r_percent_error,", 0), 0u) << line;
        int n = 0;
        while (std::getline(csv, line)) {
            ++n;
            rows[t - 1] += line.substr(0, line.rfind(',')) + "\n";  // without the seconds
        }
        EXPECT_EQ(n, 6);  // (2 + 1 values) x 2 repeats
        std::istringstream sum(read(out / "summary.csv"));
        int m = -1;
        while (std::getline(sum, line)) ++m;
        EXPECT_EQ(m, 3);
        EXPECT_TRUE(std::filesystem::exists(out / "target.exr"));
    }
    EXPECT_EQ(rows[0], rows[1]);
    EXPECT_NE(rows[0].find("mutation,0.2,1,2,"), std::string::npos) << rows[0];  // repeat 1 has seed 2
}

// mpirun -np 2: the fits are spread over two ranks and rank 0 writes the same rows (apart from the
// seconds) as a single process.
TEST_F(Cli, StudyUnderMpiWritesTheSameRowsAsOneProcess) {
    const std::string study =
        "study " + scene + " --truth " + truth + " --sweep mutation=0.3,0.8 --repeats 3 --generations 3 -o ";
    const CliRun one = run(study + (dir / "one").string());
    ASSERT_EQ(one.code, 0) << one.out;
    const std::string mpirun =
        std::string("mpirun -np 2 --oversubscribe ") + (geteuid() == 0 ? "--allow-run-as-root " : "");
    const CliRun two = run(study + (dir / "two").string(), mpirun);
    ASSERT_EQ(two.code, 0) << two.out;
    auto rows = [](const std::string& text) {
        std::istringstream in(text);
        std::string out, line;
        while (std::getline(in, line)) out += line.substr(0, line.rfind(',')) + "\n";
        return out;
    };
    const std::string a = rows(read(dir / "one" / "study.csv")), b = rows(read(dir / "two" / "study.csv"));
    EXPECT_EQ(std::count(a.begin(), a.end(), '\n'), 7);  // header + 2 values x 3 repeats
    EXPECT_EQ(a, b);
    EXPECT_EQ(std::count(two.out.begin(), two.out.end(), '\n'), std::count(one.out.begin(), one.out.end(), '\n'))
        << "only rank 0 reports:\n"
        << two.out;
}

// --strip lays out Figure 2 (target, every --progress-every generations, the fit) in strip.png.
TEST_F(Cli, FitStripWritesFigureTwo) {
    const std::string target = (dir / "t.png").string();
    ASSERT_EQ(run("render " + scene + " --material " + truth + " -o " + target).code, 0);
    const auto out = dir / "fit";
    const CliRun r = run("fit " + scene + " " + target +
                         " --optimizer ga --generations 4 --progress-every 2 --strip -q -o " + out.string());
    ASSERT_EQ(r.code, 0) << r.out;
    for (const char* f : {"target.png", "gen_000.png", "gen_002.png", "gen_004.png", "strip.png"})
        EXPECT_TRUE(std::filesystem::exists(out / f)) << f;
    EXPECT_GT(std::filesystem::file_size(out / "strip.png"), 1000u);
}

// --plot draws Figure 1 through tools/plot_study.py (Debian's matplotlib).
// A study over several views (issue 17): each view's target rendered from the truth, every fit on
// all of them; --target cannot stand for several views.
TEST_F(Cli, StudyOverSeveralViewsFitsThemTogether) {
    const std::string scene2 = testing::write_file(dir / "scene2.json", R"({
  "camera": {"type": "perspective", "eye": [0, 0, 4], "look_at": [0, 0, 0], "fov_y_deg": 35, "width": 48, "height": 40},
  "lights": [{"type": "point", "position": [-4, 1, 2], "intensity": [10, 10, 10]}],
  "shapes": [{"type": "sphere", "center": [0, 0, 0], "radius": 1}]
})");
    const CliRun r = run("study " + scene + " --view " + scene2 + " --truth " + truth +
                         " --optimizer varpro --repeats 1 -o " + (dir / "study").string());
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_TRUE(std::filesystem::exists(dir / "study" / "target_2.exr"));
    const std::string csv = read(dir / "study" / "study.csv");
    EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 2) << csv;  // the header and one fit
    const CliRun bad = run("study " + scene + " --view " + scene2 + " --truth " + truth + " --target " +
                           (dir / "study" / "target.exr").string() + " -o " + (dir / "bad").string());
    EXPECT_EQ(bad.code, 2) << bad.out;
    EXPECT_NE(bad.out.find("--view: the views' targets are rendered from the truth"), std::string::npos) << bad.out;
}

TEST_F(Cli, StudyPlotsTheFigure) {
    const auto out = dir / "study";
    const CliRun r = run("study " + scene + " --truth " + truth +
                         " --sweep crossover=0.4,0.8 --repeats 2 --generations 2" + " --plot -o " + out.string());
    ASSERT_EQ(r.code, 0) << r.out;
    for (const char* f : {"figure1.png", "figure1.svg"}) {
        EXPECT_TRUE(std::filesystem::exists(out / f)) << f;
        EXPECT_GT(std::filesystem::file_size(out / f), 1000u) << f;
    }
}

TEST_F(Cli, SameSeedSameResultWhateverTheThreadCount) {
    const std::string target = (dir / "t.png").string();
    ASSERT_EQ(run("render " + scene + " --material " + truth + " -o " + target).code, 0);
    std::string materials[2];
    for (int t = 1; t <= 2; ++t) {
        const auto out = dir / ("fit" + std::to_string(t));
        const CliRun r = run("fit " + scene + " " + target + " -o " + out.string() +
                             " --optimizer ga --generations 8 -q --threads " + std::to_string(t));
        ASSERT_EQ(r.code, 0) << r.out;
        materials[t - 1] = read(out / "material.json");
    }
    EXPECT_EQ(materials[0], materials[1]);
}

// The plastic model's default plan (variable projection, whose bases and objective spread over
// the workers, then BOBYQA), with a fitted ambient: the same files on one thread and on two.
TEST_F(Cli, PlasticSameResultWhateverTheThreadCount) {
    const std::string target = (dir / "p.png").string();
    ASSERT_EQ(run("render " + scene +
                  " --ambient 0.02,0.02,0.03 --material '{\"model\":\"plastic\",\"kd\":[0.5,0.3,0.2],\"alpha\":0.1,"
                  "\"eta\":1.4}' -o " + target)
                  .code,
              0);
    std::string materials[2], results[2];
    for (int t = 1; t <= 2; ++t) {
        const auto out = dir / ("plastic" + std::to_string(t));
        const CliRun r = run("fit " + scene + " " + target + " --model plastic --fit-ambient -o " + out.string() +
                             " --max-evaluations 400 -q --threads " + std::to_string(t));
        ASSERT_EQ(r.code, 0) << r.out;
        materials[t - 1] = read(out / "material.json");
        Json j = parse_json_file((out / "result.json").string());
        results[t - 1] = j["parameters"].dump() + j["interval"]["parameters"].dump();  // the profile's too
    }
    EXPECT_EQ(materials[0], materials[1]);
    EXPECT_EQ(results[0], results[1]);
}

struct BadRun {
    std::string args, expected;
};

class CliErrors : public Cli, public ::testing::WithParamInterface<BadRun> {};

TEST_P(CliErrors, ExitTwoWithOneLineNamingTheProblem) {
    std::string args = GetParam().args;
    auto subst = [&](const std::string& key, const std::string& value) {
        for (auto pos = args.find(key); pos != std::string::npos; pos = args.find(key, pos + value.size()))
            args.replace(pos, key.size(), value);
    };
    testing::write_file(dir / "small.exr", "");
    subst("SCENE", scene);
    subst("TRUTH", truth);
    subst("DIR", dir.string());
    if (args.find("TARGET") != std::string::npos) {
        ASSERT_EQ(run("render " + scene + " --material " + truth + " -o " + (dir / "t.exr").string()).code, 0);
        subst("TARGET", (dir / "t.exr").string());
    }
    const CliRun r = run(args);
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_NE(r.out.find(GetParam().expected), std::string::npos) << r.out;
    EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
}

INSTANTIATE_TEST_SUITE_P(
    All, CliErrors,
    ::testing::Values(
        BadRun{"render DIR/none.json --material TRUTH -o DIR/x.exr", "none.json: scene file not found"},
        BadRun{"render SCENE --material TRUTH -o DIR/x.tga", "unsupported image type '.tga'"},
        BadRun{"render SCENE --material '{\"model\": \"phong\"}' -o DIR/x.exr",
               "--material: kd: missing required field"},
        BadRun{"fit SCENE DIR/none.exr -o DIR/out", "none.exr: file not found"},
        BadRun{"fit SCENE TARGET -o DIR/out --fix kz=1",
               "--fix: unknown parameter 'kz' for model phong; did you mean 'ks'?"},
        BadRun{"fit SCENE TARGET -o DIR/out --crossover 1.5", "--crossover: 1.5: expected a probability in [0, 1]"},
        BadRun{"fit SCENE TARGET -o DIR/out --population 1", "--population: 1: expected at least 2 individuals"},
        BadRun{"fit SCENE TARGET -o DIR/out --model ward", "--model: unknown model 'ward'"},
        BadRun{"fit SCENE TARGET -o DIR/out --init clever", "--init: 'clever': expected 'paper' or 'random'"},
        BadRun{"fit SCENE TARGET -o DIR/out --truth DIR/none.json", "none.json: file not found"},
        BadRun{"fit SCENE TARGET -o DIR/out --mask DIR/small.exr", "small.exr: cannot read EXR"},
        BadRun{"fit SCENE TARGET -o DIR/out --model dipole --components multiple,glow",
               "--components: unknown component 'glow' (expected multiple, single, specular)"},
        BadRun{"fit SCENE TARGET -o DIR/out --entry-transmission diffuse",
               "--entry-transmission: only the dipole model has components (use --model dipole)"},
        BadRun{"fit SCENE TARGET -o DIR/out --model dipole --entry-transmission pbrt",
               "--entry-transmission: 'pbrt': expected 'fresnel' or 'diffuse'"},
        BadRun{"fit SCENE TARGET -o DIR/out --model dipole --fix eta=0.8",
               "--fix: eta=0.8: expected a relative index of refraction in [1, 3]"},
        BadRun{"fit SCENE TARGET -o DIR/out --model dipole --components multiple --fix b_deg=10",
               "--fix: b_deg is not used by the chosen components (add 'specular')"},
        BadRun{"fit SCENE TARGET -o DIR/out --model dipole --max-spacing 0",
               "--max-spacing: 0: expected a point spacing > 0 (mm)"},
        BadRun{"fit SCENE TARGET -o DIR/out --model dipole --max-cache-mib 0",
               "--max-cache-mib: 0: expected a size > 0 (MiB)"},
        BadRun{"fit SCENE TARGET -o DIR/out --optimizer lbfgs",
               "--optimizer: 'lbfgs': expected ga, cmaes, de, varpro, bobyqa, nelder-mead, or ga, cmaes, de or varpro "
               "followed by +bobyqa or +nelder-mead"},
        BadRun{"fit SCENE TARGET -o DIR/out --optimizer varpro --fix ks=0.3",
               "--optimizer: varpro solves the linear parameters and searches the others: it needs the phong model "
               "with kd, ks and b_deg all free"},
        BadRun{"fit SCENE TARGET -o DIR/out --model plastic --optimizer varpro --fix kd_g=0.3",
               "or the plastic model with kd free"},
        BadRun{"fit SCENE TARGET -o DIR/out --model dipole --components specular --fit-ambient",
               "--fit-ambient: ambient light reaches the translucent model's multiple scattering only; add 'multiple' "
               "to --components"},
        BadRun{"fit SCENE TARGET -o DIR/out --model plastic --fix alpha=0",
               "--fix: alpha=0: expected a GGX roughness in (0, 1]"},
        BadRun{"fit SCENE TARGET -o DIR/out --model plastic --fix eta=3.5",
               "--fix: eta=3.5: expected a relative index of refraction in [1, 3]"},
        BadRun{"fit SCENE TARGET -o DIR/out --pixel-noise 2",
               "--pixel-noise: 2: expected a standard deviation in [0, 1]"},
        BadRun{"fit SCENE TARGET -o DIR/out --model-error 0.7",
               "--model-error: 0.7: expected a relative model-data difference in [0, 0.5]"},
        BadRun{"fit SCENE TARGET -o DIR/out --target-encoding gamma",
               "--target-encoding: 'gamma': expected 'srgb' or 'linear'"},
        BadRun{"fit SCENE TARGET -o DIR/out --target-encoding srgb",
               "t.exr: --target-encoding srgb: EXR, PFM and HDR images hold linear values"},
        BadRun{"fit SCENE TARGET -o DIR/out --model dipol",
               "--model: unknown model 'dipol' (expected 'phong', 'dipole' or 'plastic'); did you mean 'dipole'?"},
        BadRun{"study SCENE --truth TRUTH -o DIR/st --sweep mutaton=0.1",
               "--sweep: unknown GA parameter 'mutaton' (expected replacement, crossover, mutation, mutation-range, "
               "population or generations); did you mean 'mutation'?"},
        BadRun{"study SCENE --truth TRUTH -o DIR/st --sweep population=10.5",
               "--sweep: population: 10.5: expected a whole number"},
        BadRun{"study SCENE --truth TRUTH -o DIR/st --sweep crossover=0.5,x",
               "--sweep: crossover: 'x' is not a number"},
        BadRun{"study SCENE --truth TRUTH -o DIR/st --sweep mutation=1.5",
               "--sweep: mutation: 1.5: expected a probability in [0, 1]"},
        BadRun{"study SCENE --truth TRUTH -o DIR/st --model dipole", "--model: dipole but the truth"},
        BadRun{"import-diligent DIR/nowhere --image 052 -o DIR/s.json", "nowhere: not a folder"},
        BadRun{"import-diligent " MATFIT_SOURCE_DIR "/scenes/diligent-ball --image 999 -o DIR/s.json",
               "filenames.txt: no photograph named '999' (it lists 96: 001.png, 002.png, 003.png, ...)"},
        BadRun{"import-diligent " MATFIT_SOURCE_DIR "/scenes/diligent-ball --image 002 -o DIR/s.json",
               "diligent-ball/002.png: not found"},
        BadRun{"import-diligent " MATFIT_SOURCE_DIR "/scenes/diligent-ball --image 052 -o DIR/s.txt",
               "expected a .json scene file"},
        BadRun{"compare SCENE TARGET --material '{\"model\": \"phong\", \"kd\": [1, 1, 1], \"ks\": 0, \"b_deg\": 0}'",
               "--material: b_deg"},
        BadRun{"fit SCENE TARGET -o DIR/out --fix ks=0 --fix b_deg=5",
               "--fix: b_deg is not used when ks = 0 (a Lambertian fit)"},
        BadRun{"frobnicate", "frobnicate"}),
    [](const auto& c) { return testing::case_name(c.index, c.param.args); });

// The fit path's tables are estimated before they are built and refused with the figure.
TEST_F(Cli, DipoleFitRefusesTablesBeyondTheMemoryLimit) {
    const std::string target = (dir / "t.exr").string();
    ASSERT_EQ(run("render " + scene + " --material '{\"preset\": \"marble\"}' -o " + target).code, 0);
    const CliRun r =
        run("fit " + scene + " " + target + " --model dipole -q --max-cache-mib 1 -o " + (dir / "out").string());
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_NE(r.out.find("MiB, more than the limit of 1 MiB; lower the resolution or the samples per pixel, or raise "
                         "--max-cache-mib"),
              std::string::npos)
        << r.out;
}

TEST_F(Cli, DipoleFitReportsUnusedParametersAndTheLocalStage) {
    const std::string mat =
        testing::write_file(dir / "marble.json", R"({"preset": "marble", "components": ["multiple", "single"]})");
    const std::string target = (dir / "t.exr").string();
    ASSERT_EQ(run("render " + scene + " --material " + mat + " -o " + target).code, 0);
    const auto out = dir / "out";
    const CliRun r =
        run("fit " + scene + " " + target + " -o " + out.string() + " --model dipole --components multiple,single" +
            " --population 6 --generations 2 --optimizer ga+nelder-mead --max-evaluations 40 --truth " + mat);
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("b_deg           unused"), std::string::npos) << r.out;
    // Said before the tables' set-up, which takes seconds.
    EXPECT_NE(r.out.find("tabulating the translucent model for "), std::string::npos) << r.out;
    EXPECT_LT(r.out.find("tabulating the translucent model for "), r.out.find("generation 0/2")) << r.out;
    const Json res = Json::parse(read(out / "result.json"));
    EXPECT_EQ(res["unused"], Json::array({"b_deg"}));
    EXPECT_FALSE(res["percent_error"].contains("b_deg"));
    EXPECT_EQ(res["material"]["components"], Json::array({"multiple", "single"}));
    EXPECT_EQ(res["optimizer"]["local"]["method"], "nelder-mead");
    EXPECT_EQ(res["evaluations"].get<int>(), 40);  // the budget covers both stages
    EXPECT_LE(res["final_error"].get<double>(), res["optimizer"]["local"]["start_error"].get<double>());
    for (const char* f : {"material.json", "history.csv", "best.png", "gen_000.png"})
        EXPECT_TRUE(std::filesystem::exists(out / f)) << f;
}

TEST_F(Cli, TargetOfTheWrongSizeIsRefused) {
    const std::string other = testing::write_file(
        dir / "other.json",
        std::string(kScene).replace(std::string(kScene).find("\"width\": 48"), 11, "\"width\": 50"));
    ASSERT_EQ(run("render " + other + " --material " + truth + " -o " + (dir / "t50.exr").string()).code, 0);
    const CliRun r = run("fit " + scene + " " + (dir / "t50.exr").string() + " -o " + (dir / "out").string());
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.out.find("target is 50x40 but the camera is 48x40"), std::string::npos) << r.out;
}

// The issue's translucent acceptance case, through the demo: the paper's Table 3 marble (eta 1.5,
// g 0.5, sigma_s [2.19 2.62 3.0], sigma_a [0.0021 0.0041 0.0071], b 20) on the bunny (128x128,
// scenes/bunny/translucent.json), fitted with the paper's GA then BOBYQA: eta, sigma_s and b within
// 10%, sigma_a within 20%. docs/models.md gives what the GA alone reaches.
TEST(CliDemo, DipoleMarbleOnTheBunnyWithinTheIssuesBounds) {
    const auto dir = testing::temp_dir();
    // The Table 3 reproduction is tested here, not the intervals (which would triple its time).
    const CliRun r = run("demo --model dipole --no-profile -o " + (dir / "demo").string());
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("Table 3"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("gen 50"), std::string::npos) << r.out;
    const Json res = Json::parse(read(dir / "demo" / "fit" / "result.json"));
    for (const char* p : {"eta", "sigma_s_r", "sigma_s_g", "sigma_s_b", "b_deg"})
        EXPECT_LT(res["percent_error"][p].get<double>(), 10.0) << p;
    for (const char* p : {"sigma_a_r", "sigma_a_g", "sigma_a_b"})
        EXPECT_LT(res["percent_error"][p].get<double>(), 20.0) << p;
    EXPECT_LE(res["evaluations"].get<int>(), 2601);  // the GA's 1,601 and at most 1,000 for BOBYQA
}

TEST(CliDemo, RunsAndPrintsTheTable) {
    const auto dir = testing::temp_dir();
    const CliRun r = run("demo -o " + (dir / "demo").string());
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("kd_r"), std::string::npos);
    EXPECT_NE(r.out.find("b_deg"), std::string::npos);
    EXPECT_TRUE(std::filesystem::exists(dir / "demo" / "fit" / "best.png"));
    // The paper's GA and the default side by side, and the default fit's report.
    EXPECT_NE(r.out.find("paper's GA"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("varpro+bobyqa"), std::string::npos) << r.out;
    EXPECT_TRUE(std::filesystem::exists(dir / "demo" / "fit-paper-ga" / "result.json"));
    EXPECT_NE(r.out.find("report: " + (dir / "demo" / "fit" / "report.html").string()), std::string::npos) << r.out;
    EXPECT_TRUE(std::filesystem::exists(dir / "demo" / "fit" / "report" / "view_1_difference.png"));
}

}  // namespace matfit

namespace matfit {

// Renders `truth` in a shipped scene (noise-free EXR), fits it back with `flags`, returns result.json.
static Json fit_shipped(const std::string& scene_file, const std::string& truth_json, const std::string& flags) {
    const auto dir = testing::temp_dir();
    const std::string scene = std::string(MATFIT_SOURCE_DIR) + "/scenes/" + scene_file;
    const std::string truth = testing::write_file(dir / "truth.json", truth_json);
    const std::string target = (dir / "t.exr").string();
    EXPECT_EQ(run("render " + scene + " --material " + truth + " -o " + target).code, 0);
    const CliRun r =
        run("fit " + scene + " " + target + " -o " + (dir / "fit").string() + " --truth " + truth + " -q " + flags);
    EXPECT_EQ(r.code, 0) << r.out;
    return Json::parse(read(dir / "fit" / "result.json"));
}

constexpr const char* kBunnyPhong = R"({"model": "phong", "kd": [0.7, 0.4, 0.2], "ks": 0.3, "b_deg": 15})";

// The profile intervals as a user sees them (issue 17): result.json's interval per parameter
// around the fit, the parameters wider than 10% named in the table, the noise-only uncertainty
// named so, and --no-profile leaving the intervals out.
TEST(CliIntervals, ReportedPerParameterAndNamedWhenWide) {
    const Json res = fit_shipped("bunny/scene.json", kBunnyPhong, "--model-error 0.02");
    ASSERT_TRUE(res.contains("interval")) << res.dump(1);
    const Json& iv = res["interval"];
    EXPECT_EQ(iv["model_error"].get<double>(), 0.02);
    EXPECT_GT(iv["evaluations"].get<int>(), 0);
    for (const char* p : {"kd_r", "kd_g", "kd_b", "ks", "b_deg"}) {
        const double v = res["parameters"][p].get<double>();
        const Json& q = iv["parameters"][p];
        ASSERT_TRUE(q["low"].is_number() && q["high"].is_number()) << p << q.dump();
        EXPECT_LT(q["low"].get<double>(), v) << p;
        EXPECT_GT(q["high"].get<double>(), v) << p;
    }
    // ks trades with kd along the highlight: at 2% model error its interval is far wider than 10%.
    EXPECT_NE(std::find(iv["wide"].begin(), iv["wide"].end(), Json("ks")), iv["wide"].end()) << iv.dump(1);
    EXPECT_EQ(res["uncertainty"]["noise_model"].get<std::string>().rfind("noise only", 0), 0u);

    const auto dir = testing::temp_dir();
    const std::string scene = std::string(MATFIT_SOURCE_DIR) + "/scenes/bunny/scene.json";
    const std::string truth = testing::write_file(dir / "truth.json", kBunnyPhong);
    EXPECT_EQ(run("render " + scene + " --material " + truth + " -o " + (dir / "t.exr").string()).code, 0);
    const CliRun r = run("fit " + scene + " " + (dir / "t.exr").string() + " -o " + (dir / "fit").string());
    EXPECT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("interval wider than 10% of the value: "), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("low"), std::string::npos) << r.out;
    const CliRun quick =
        run("fit " + scene + " " + (dir / "t.exr").string() + " -o " + (dir / "quick").string() + " --no-profile");
    EXPECT_EQ(quick.code, 0) << quick.out;
    EXPECT_FALSE(Json::parse(read(dir / "quick" / "result.json")).contains("interval"));
}

// Issue 5's acceptance cases for the default optimiser (no --optimizer): on noise-free renders,
// every Phong parameter within 0.5% and every dipole parameter within 5%, in at most 2,000
// evaluations.
TEST(CliDefault, PhongBunnyEveryParameterWithinHalfAPercent) {
    const Json res = fit_shipped("bunny/scene.json", kBunnyPhong, "");
    EXPECT_EQ(res["optimizer"]["method"], "varpro+bobyqa");
    EXPECT_LE(res["evaluations"].get<int>(), 2000);
    for (const char* p : {"kd_r", "kd_g", "kd_b", "ks", "b_deg"})
        EXPECT_LT(res["percent_error"][p].get<double>(), 0.5) << p;
}

TEST(CliDefault, DipoleMarbleBunnyEveryParameterWithinFivePercent) {
    const Json res =
        fit_shipped("bunny/translucent.json", R"({"model": "dipole", "eta": 1.5, "g": 0.5, "sigma_s": [2.19, 2.62, 3.0],
                                                              "sigma_a": [0.0021, 0.0041, 0.0071], "b_deg": 20})",
                    "--model dipole --no-profile");  // the search is tested here, not the intervals
    EXPECT_EQ(res["optimizer"]["method"], "ga+bobyqa");
    EXPECT_LE(res["evaluations"].get<int>(), 2000);
    for (const auto& [name, pct] : res["percent_error"].items()) EXPECT_LT(pct.get<double>(), 5.0) << name;
}

// --fit-exposure: with Phong, a global scale and kd, ks are one degree of freedom (only their
// products are seen), which the uncertainty flags; with ks known the exposure is recovered.
TEST(CliExposure, PhongExposureIsFlaggedUntilKsIsKnown) {
    const Json loose = fit_shipped("bunny/scene.json", kBunnyPhong, "--fit-exposure --optimizer ga+bobyqa");
    const Json& u = loose["uncertainty"];
    EXPECT_FALSE(u["parameters"]["exposure"]["constrained"].get<bool>()) << u.dump(1);
    EXPECT_NEAR(std::abs(u["parameters"]["exposure"]["correlation"].get<double>()), 1.0, 0.01) << u.dump(1);
    const Json fixed =
        fit_shipped("bunny/scene.json", kBunnyPhong, "--fit-exposure --optimizer ga+bobyqa --fix ks=0.3");
    EXPECT_TRUE(fixed["uncertainty"]["parameters"]["exposure"]["constrained"].get<bool>());
    EXPECT_LT(fixed["percent_error"]["exposure"].get<double>(), 1.0);
    EXPECT_LT(fixed["percent_error"]["kd_r"].get<double>(), 1.0);
}

// skin1's diffusion length (0.68 mm) is below the fit's 1 mm point spacing: the fit rebuilds its
// tables at half of it and polishes there, which brings every parameter of the Buddha within 3%
// (7% on the 1 mm tables, docs/optimizers.md).
TEST(CliDefault, DipoleRefinesThePointSpacingForAShortDiffusionLength) {
    const Json res =
        fit_shipped("buddha/translucent.json",
                    R"({"model": "dipole", "preset": "skin1", "eta": 1.4, "g": 0.3, "b_deg": 15})",
                    "--model dipole --no-profile");
    ASSERT_TRUE(res["optimizer"].contains("refinement")) << res.dump(1);
    const Json& r = res["optimizer"]["refinement"];
    EXPECT_NEAR(r["spacing_mm"].get<double>(), 0.35, 0.03);
    EXPECT_LE(r["final_error"].get<double>(), r["start_error"].get<double>());
    EXPECT_LE(res["evaluations"].get<int>(), 2000);
    for (const auto& [name, pct] : res["percent_error"].items()) EXPECT_LT(pct.get<double>(), 3.0) << name;
}

// The issue's acceptance case: the shipped bunny (256x256, two point lights), truth
// kd = [0.7, 0.4, 0.2], ks = 0.3, b = 15 deg, every parameter within 5% (with mutation 0.3 and
// 100 generations; docs/models.md gives what the paper's own defaults reach).
TEST(CliBunny, EveryPhongParameterWithinFivePercent) {
    const Json res = fit_shipped("bunny/scene.json", kBunnyPhong,
                                 "--optimizer ga --mutation 0.3 --generations 100 --seed 1 --progress-every 0");
    for (const char* p : {"kd_r", "kd_g", "kd_b", "ks", "b_deg"})
        EXPECT_LT(res["percent_error"][p].get<double>(), 5.0) << p;
}

// import-diligent: one directional light from row i of the folder's tables (travelling against
// the listed direction, which points at the light), the normal map and the mask.
TEST_F(Cli, ImportDiligentWritesTheRowsLight) {
    const std::string folder = std::string(MATFIT_SOURCE_DIR) + "/scenes/diligent-ball";
    const std::string out = (dir / "ball.json").string();
    const CliRun r = run("import-diligent " + folder + " --image 052.png -o " + out);
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("row 52"), std::string::npos) << r.out;
    const Json s = parse_json_file(out);
    // Row 52 of light_directions.txt and light_intensities.txt.
    const double to_light[3] = {0.0451, -0.0618, 0.9971}, intensity[3] = {0.9085, 1.1260, 1.5798};
    const double len = std::sqrt(to_light[0] * to_light[0] + to_light[1] * to_light[1] + to_light[2] * to_light[2]);
    ASSERT_EQ(s["lights"].size(), 1u);
    for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(s["lights"][0]["direction"][c].get<double>(), -to_light[c] / len, 1e-12) << c;
        EXPECT_DOUBLE_EQ(s["lights"][0]["irradiance"][c].get<double>(), intensity[c]) << c;
    }
    EXPECT_EQ(s["camera"]["type"], "orthographic");
    EXPECT_EQ(s["camera"]["width"], 160);
    EXPECT_EQ(s["shapes"][0]["type"], "normal_map");
    // The written scene renders: the lit ball covers the mask's 15,791 pixels.
    const CliRun c = run("compare " + out + " " + folder +
                         "/052.png --target-encoding linear --material "
                         "'{\"model\": \"phong\", \"kd\": [0.15, 0.13, 0.08], \"ks\": 0.2, \"b_deg\": 5}'");
    ASSERT_EQ(c.code, 0) << c.out;
    EXPECT_NE(c.out.find("over 15783 object pixels (8 clipped left out)"), std::string::npos) << c.out;
}

// import-diligent --shape sphere: the sphere of the mask's silhouette, checked on a folder of a
// disc of known centre and radius (rasterised at the pixel centres: the area-equivalent circle
// finds it to a small fraction of a pixel) whose normal map is that sphere's; the mask goes with
// the views of a capture, and a normal map of a smaller sphere is reported as departing from it.
TEST_F(Cli, ImportDiligentSphereIsTheMasksSilhouette) {
    const std::filesystem::path folder = dir / "disc";
    std::filesystem::create_directories(folder);
    const int w = 64, h = 48;
    const double cx = 3.3, cy = -2.6, radius = 17.4;  // scene units = pixels, x right, y up, origin at the centre
    const auto write_folder = [&](double map_radius) {
        Image mask(w, h), normals(w, h);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const double px = x + 0.5 - 0.5 * w, py = 0.5 * h - (y + 0.5);
                const double dx = (px - cx) / radius, dy = (py - cy) / radius;
                if (dx * dx + dy * dy >= 1) continue;
                mask.set(x, y, Rgb(1, 1, 1));
                // The map's normal: that of a sphere of radius map_radius about the same centre
                // (clamped to its rim), stored as (n + 1) / 2 in a PNG (write_image sRGB-encodes).
                double mx = (px - cx) / map_radius, my = (py - cy) / map_radius;
                const double r = std::sqrt(mx * mx + my * my);
                if (r > 0.999) mx *= 0.999 / r, my *= 0.999 / r;
                const double n[3] = {mx, my, std::sqrt(1 - mx * mx - my * my)};
                normals.set(x, y,
                            Rgb(srgb_decode((n[0] + 1) / 2), srgb_decode((n[1] + 1) / 2), srgb_decode((n[2] + 1) / 2)));
            }
        write_image((folder / "mask.png").string(), mask);
        write_image((folder / "Normal_gt.png").string(), normals, 16);
    };
    write_folder(radius);
    testing::write_file(folder / "filenames.txt", "001.png\n002.png\n");
    testing::write_file(folder / "light_directions.txt", "0 0 1\n0.6 0 0.8\n");
    testing::write_file(folder / "light_intensities.txt", "1 1 1\n1 1 1\n");
    write_image((folder / "001.png").string(), Image(w, h), 16);
    write_image((folder / "002.png").string(), Image(w, h), 16);
    const std::string out = (dir / "disc.json").string();
    const CliRun r = run("import-diligent " + folder.string() + " --image 001 --shape sphere -o " + out);
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("--mask " + (folder / "mask.png").string()), std::string::npos) << r.out;  // the fit command
    const Json shape = parse_json_file(out)["shapes"][0];
    EXPECT_EQ(shape["type"], "sphere");
    EXPECT_NEAR(shape["center"][0].get<double>(), cx, 0.05);
    EXPECT_NEAR(shape["center"][1].get<double>(), cy, 0.05);
    EXPECT_DOUBLE_EQ(shape["center"][2].get<double>(), 0);
    EXPECT_NEAR(shape["radius"].get<double>(), radius, 0.1);
    const auto rms_deg = [](const std::string& text) {
        const std::size_t at = text.find("differs from it by ");
        return at == std::string::npos ? -1.0 : std::stod(text.substr(at + 19));
    };
    EXPECT_GE(rms_deg(r.out), 0) << r.out;
    EXPECT_LT(rms_deg(r.out), 0.5) << r.out;  // the map is this sphere's, to its 16-bit storage
    EXPECT_EQ(r.out.find("warning"), std::string::npos) << r.out;
    // A map of a sphere 5% smaller: its rim normals tilt by up to tens of degrees.
    write_folder(0.95 * radius);
    const CliRun small =
        run("import-diligent " + folder.string() + " --image 001,002 --shape sphere -o " + (dir / "cap.json").string());
    ASSERT_EQ(small.code, 0) << small.out;
    EXPECT_GT(rms_deg(small.out), 3) << small.out;
    const Json cap = parse_json_file((dir / "cap.json").string());
    ASSERT_EQ(cap["views"].size(), 2u);
    for (const auto& v : cap["views"]) EXPECT_EQ(v["mask"], "disc/mask.png") << v.dump();
    // The default shape stays the normal map.
    ASSERT_EQ(run("import-diligent " + folder.string() + " --image 002 -o " + out).code, 0);
    EXPECT_EQ(parse_json_file(out)["shapes"][0]["type"], "normal_map");
    const CliRun bad = run("import-diligent " + folder.string() + " --image 002 --shape cube -o " + out);
    EXPECT_EQ(bad.code, 2) << bad.out;
    EXPECT_NE(bad.out.find("--shape"), std::string::npos) << bad.out;
    // A square mask (last: the normal map does not cover it) is no sphere's silhouette: a warning naming the mask.
    Image square(w, h);
    for (int y = 10; y < 38; ++y)
        for (int x = 18; x < 46; ++x) square.set(x, y, Rgb(1, 1, 1));
    write_image((folder / "mask.png").string(), square);
    const CliRun sq = run("import-diligent " + folder.string() + " --image 001 --shape sphere -o " + out);
    ASSERT_EQ(sq.code, 0) << sq.out;
    EXPECT_NE(sq.out.find("warning: " + (folder / "mask.png").string() + ": --shape sphere: the mask differs"),
              std::string::npos)
        << sq.out;
}

// compare's brightness line against targets whose gains are known: rendered under the same lights
// times (1.1, 1.2, 1.3) the target is the render times those per channel (the renderer is linear in
// the lights), so the ratios are those gains, and the best grey gain lowers the error; under lights
// 1.25 times brighter the best gain is 1.25 and the error at it the render's against itself.
// A black render has no ratio and a gain of 1.
TEST_F(Cli, CompareReportsTheRendersBrightnessAgainstTheTarget) {
    auto scene_times = [&](double r, double g, double b, const std::string& name) {
        const std::string text = std::string(R"({
  "camera": {"type": "perspective", "eye": [0, 0, 4], "look_at": [0, 0, 0], "fov_y_deg": 35, "width": 48, "height": 40},
  "lights": [{"type": "point", "position": [3, 3, 4], "intensity": [)") +
                                 std::to_string(14 * r) + ", " + std::to_string(14 * g) + ", " + std::to_string(14 * b) +
                                 R"(]},
             {"type": "directional", "direction": [1, 0, -1], "irradiance": [)" +
                                 std::to_string(0.4 * r) + ", " + std::to_string(0.4 * g) + ", " +
                                 std::to_string(0.4 * b) + R"(]}],
  "shapes": [{"type": "sphere", "center": [0, 0, 0], "radius": 1}]
})";
        return testing::write_file(dir / name, text);
    };
    struct Case {
        double r, g, b;
    };
    for (const Case c : {Case{1.1, 1.2, 1.3}, Case{1.25, 1.25, 1.25}, Case{1, 1, 1}}) {
        const std::string target = (dir / "bright.exr").string();
        ASSERT_EQ(run("render " + scene_times(c.r, c.g, c.b, "bright.json") + " --material " + truth + " -o " + target)
                      .code,
                  0);
        const std::string out = (dir / "cmp").string();
        const CliRun r = run("compare " + scene + " " + target + " --material " + truth + " -o " + out);
        ASSERT_EQ(r.code, 0) << r.out;
        EXPECT_NE(r.out.find("brightness: target / render"), std::string::npos) << r.out;
        const Json res = Json::parse(read(std::filesystem::path(out) / "compare.json"));
        const double gains[3] = {c.r, c.g, c.b};
        for (int k = 0; k < 3; ++k) EXPECT_NEAR(res["brightness_ratio"][k].get<double>(), gains[k], 1e-4) << k;
        const double gain = res["best_gain"], at_gain = res["error_at_best_gain"], error = res["error"];
        EXPECT_LE(at_gain, error);
        if (c.r == c.b) {  // grey: the gain itself, and the error at it the render's own (float rounding)
            EXPECT_NEAR(gain, c.r, 1e-4);
            EXPECT_LT(at_gain, 1e-9);
        } else {  // tinted: a grey gain between the channels' removes part of the error
            EXPECT_GT(gain, c.r);
            EXPECT_LT(gain, c.b);
            EXPECT_LT(at_gain, 0.5 * error);
        }
    }
    // A black render: no ratio (null), and every gain alike, so 1.
    const std::string black = R"({"model": "phong", "kd": [0, 0, 0], "ks": 0, "b_deg": 12})";
    const std::string out = (dir / "black").string();
    const CliRun r = run("compare " + scene + " " + (dir / "bright.exr").string() + " --material '" + black + "' -o " + out);
    ASSERT_EQ(r.code, 0) << r.out;
    const Json res = Json::parse(read(std::filesystem::path(out) / "compare.json"));
    for (int k = 0; k < 3; ++k) EXPECT_TRUE(res["brightness_ratio"][k].is_null()) << k;
    EXPECT_EQ(res["best_gain"].get<double>(), 1.0);
    EXPECT_EQ(res["error_at_best_gain"].get<double>(), res["error"].get<double>());
}

// The issue's validation on real photographs: Phong fitted to one photograph of the DiLiGenT ball
// predicts the five others (their own lights, never seen by the fit) better than a Lambertian
// fit (ks = 0) does, photograph by photograph (docs/real-data.md; tools/relight.sh).
TEST_F(Cli, PhongFittedToOneRealPhotoPredictsTheOthersBetterThanLambertian) {
    const std::string train = diligent_scene("052"), photo = diligent + "/052.png";
    const CliRun p = run("fit " + train + " " + photo + " --target-encoding linear -q -o " + (dir / "phong").string());
    ASSERT_EQ(p.code, 0) << p.out;
    const CliRun l = run("fit " + train + " " + photo + " --target-encoding linear -q --fix ks=0 -o " +
                         (dir / "lambertian").string());
    ASSERT_EQ(l.code, 0) << l.out;
    const Json phong = parse_json_file((dir / "phong/result.json").string());
    EXPECT_EQ(phong["clipped_pixels"], 8);  // the highlight's core clips at 65535: left out
    EXPECT_GT(phong["material"]["ks"].get<double>(), 0.05);
    const Json lambertian = parse_json_file((dir / "lambertian/result.json").string());
    EXPECT_EQ(lambertian["unused"][0], "b_deg");
    for (const char* name : {"001", "019", "037", "073", "091"}) {
        const std::string s = diligent_scene(name), target = diligent + "/" + name + ".png";
        const double e_phong = compare_error(s, target, (dir / "phong/material.json").string());
        const double e_lambert = compare_error(s, target, (dir / "lambertian/material.json").string());
        EXPECT_LT(e_phong, e_lambert) << name;
        EXPECT_LT(e_phong, 5e-4) << name;  // about 2% of the ball's mean display value, RMS
    }
}

// The layered plastic model (issue 16), fitted to the same real photograph with its default
// optimiser, predicts every other shipped photograph better than Phong does (docs/real-data.md).
TEST_F(Cli, PlasticFittedToOneRealPhotoPredictsEveryOtherBetterThanPhong) {
    const std::string train = diligent_scene("052"), photo = diligent + "/052.png";
    for (const char* model : {"phong", "plastic"}) {
        const CliRun f = run("fit " + train + " " + photo + " --target-encoding linear -q --model " + model + " -o " +
                             (dir / model).string());
        ASSERT_EQ(f.code, 0) << f.out;
    }
    const Json plastic = parse_json_file((dir / "plastic/result.json").string());
    EXPECT_EQ(plastic["optimizer"]["method"], "varpro+bobyqa");
    for (const char* name : {"001", "019", "037", "073", "091"}) {
        const std::string s = diligent_scene(name), target = diligent + "/" + name + ".png";
        EXPECT_LT(compare_error(s, target, (dir / "plastic/material.json").string()),
                  compare_error(s, target, (dir / "phong/material.json").string()))
            << name;
    }
}

// Several views (issue 17): the ball jointly from three photographs (019, 052, 091: a capture from
// import-diligent) predicts each shipped photograph it did not see (001, 037, 073) better than
// plastic fitted to 052 alone (docs/real-data.md has the table).
TEST_F(Cli, JointFitOfThreeRealPhotosPredictsTheUnseenOnesBetterThanOne) {
    const std::string capture = (dir / "joint.json").string();
    const CliRun imp = run("import-diligent " + diligent + " --image 019,052,091 -o " + capture);
    ASSERT_EQ(imp.code, 0) << imp.out;
    const Json cap = parse_json_file(capture);
    ASSERT_EQ(cap["views"].size(), 3u);
    EXPECT_EQ(cap["views"][1]["target_encoding"], "linear");
    const CliRun joint = run("fit --capture " + capture + " --model plastic -q -o " + (dir / "joint").string());
    ASSERT_EQ(joint.code, 0) << joint.out;
    EXPECT_NE(joint.out.find("view 3: "), std::string::npos) << joint.out;
    const Json res = parse_json_file((dir / "joint/result.json").string());
    ASSERT_EQ(res["views"].size(), 3u);
    EXPECT_EQ(res["optimizer"]["method"], "varpro+bobyqa");
    EXPECT_GT(res["views"][2]["cache_mib"].get<double>(), 0);
    // compare over the same capture: each view's error and the combined one, the fit's final error.
    const CliRun cmp = run("compare --capture " + capture + " --material " + (dir / "joint/material.json").string());
    ASSERT_EQ(cmp.code, 0) << cmp.out;
    const std::size_t at = cmp.out.find("combined error ");
    ASSERT_NE(at, std::string::npos) << cmp.out;
    EXPECT_NEAR(std::stod(cmp.out.substr(at + 15)), res["final_error"].get<double>(),
                1e-6 * res["final_error"].get<double>());
    EXPECT_NEAR(std::stod(cmp.out.substr(cmp.out.find("view 2: error ") + 14)), res["views"][1]["error"].get<double>(),
                1e-6 * res["views"][1]["error"].get<double>());
    const std::string train = diligent_scene("052");
    const CliRun one = run("fit " + train + " " + diligent + "/052.png --target-encoding linear -q --model plastic -o " +
                           (dir / "one").string());
    ASSERT_EQ(one.code, 0) << one.out;
    for (const char* name : {"001", "037", "073"}) {
        const std::string s = diligent_scene(name), target = diligent + "/" + name + ".png";
        EXPECT_LT(compare_error(s, target, (dir / "joint/material.json").string()),
                  compare_error(s, target, (dir / "one/material.json").string()))
            << name;
    }
}

// A fit reports no result above a better point its profile intervals met: the joint fit with
// ambient light of three photographs is ill-conditioned (the ambient trades against ks and kd
// along a flat valley, where BOBYQA's step tolerance can stop it short; docs/real-data.md), and
// where its profiles meet a lower error it polishes from there (result.json profile_polish; in
// the Release build it does, in others the search's last bits may end it at the minimum: the
// polish itself is forced in Fit.PolishesFromTheBetterPointItsProfilesMet). The paper's GA alone
// warns and says what would polish it.
TEST_F(Cli, AFitPolishesFromTheBetterPointItsProfilesMet) {
    const std::string capture = (dir / "joint.json").string();
    ASSERT_EQ(run("import-diligent " + diligent + " --image 019,052,091 -o " + capture).code, 0);
    const CliRun f = run("fit --capture " + capture + " --model plastic --fit-ambient -q -o " + (dir / "jp").string());
    ASSERT_EQ(f.code, 0) << f.out;
    EXPECT_EQ(f.out.find("stopped short"), std::string::npos) << f.out;
    const Json res = parse_json_file((dir / "jp/result.json").string());
    if (res["optimizer"].contains("profile_polish")) {
        const Json& pp = res["optimizer"]["profile_polish"];
        const double start = pp["start_error"].get<double>(), met = pp["profile_error"].get<double>();
        EXPECT_LT(met, start * (1 - 1e-3));
        EXPECT_LE(res["final_error"].get<double>(), met);
        EXPECT_EQ(res["final_error"].get<double>(), pp["final_error"].get<double>());
        EXPECT_EQ(start, res["optimizer"]["local"]["final_error"].get<double>());
    }
    EXPECT_LE(res["evaluations"].get<std::size_t>(), 2000u);  // within the default budget
    // The intervals were redone about the polished result: each bounded side brackets it.
    for (const auto& [name, iv] : res["interval"]["parameters"].items()) {
        const double v = res["parameters"][name].get<double>();
        if (iv["low"].is_number()) {
            EXPECT_LE(iv["low"].get<double>(), v) << name;
        }
        if (iv["high"].is_number()) {
            EXPECT_GE(iv["high"].get<double>(), v) << name;
        }
    }

    const CliRun ga = run("fit " + diligent_scene("052") + " " + diligent +
                          "/052.png --target-encoding linear --model plastic --optimizer ga --generations 3 "
                          "--population 8 -q -o " +
                          (dir / "ga").string());
    ASSERT_EQ(ga.code, 0) << ga.out;
    EXPECT_NE(ga.out.find("stopped short"), std::string::npos) << ga.out;
    EXPECT_NE(ga.out.find("a local stage"), std::string::npos) << ga.out;
    EXPECT_FALSE(parse_json_file((dir / "ga/result.json").string())["optimizer"].contains("profile_polish"));
}

// The ball as the exact sphere of its mask's silhouette (import-diligent --shape sphere; the
// normal map's rim is a sphere 0.44 px smaller: docs/real-data.md): plastic fitted to 052
// predicts every unseen photograph better than on the normal map, each compared over the same
// mask, and the joint fit with ambient light of 019, 052 and 091 predicts the three it did not see
// to issue 17's goal, a median of 3e-5 per channel (the error sums the three channels).
TEST_F(Cli, TheMasksSphereOfTheBallPredictsUnseenPhotosBetter) {
    const std::string mask = diligent + "/mask.png";
    const auto sphere_scene = [&](const std::string& name) {
        const std::string s = (dir / ("sphere-" + name + ".json")).string();
        EXPECT_EQ(run("import-diligent " + diligent + " --image " + name + " --shape sphere -o " + s).code, 0);
        return s;
    };
    const auto masked_error = [&](const std::string& scn, const std::string& name, const std::string& material,
                                  const std::string& extra = "") {
        const CliRun r = run("compare " + scn + " " + diligent + "/" + name + ".png --target-encoding linear --mask " +
                             mask + " --material " + material + " " + extra);
        EXPECT_EQ(r.code, 0) << r.out;
        EXPECT_NE(r.out.find("outside the mask"), std::string::npos) << r.out;
        return std::stod(r.out.substr(r.out.find("error ") + 6));
    };
    const std::string photo = diligent + "/052.png";
    for (const auto& [name, scn] :
         {std::pair{"map", diligent_scene("052")}, std::pair{"sphere", sphere_scene("052")}}) {
        const CliRun f = run("fit " + scn + " " + photo + " --target-encoding linear --mask " + mask +
                             " -q --model plastic -o " + (dir / name).string());
        ASSERT_EQ(f.code, 0) << f.out;
    }
    for (const char* name : {"001", "019", "037", "073", "091"})
        EXPECT_LT(masked_error(sphere_scene(name), name, (dir / "sphere/material.json").string()),
                  masked_error(diligent_scene(name), name, (dir / "map/material.json").string()))
            << name;

    const std::string capture = (dir / "joint.json").string();
    ASSERT_EQ(run("import-diligent " + diligent + " --image 019,052,091 --shape sphere -o " + capture).code, 0);
    const std::string joint = (dir / "joint").string();
    const CliRun j = run("fit --capture " + capture + " --model plastic --fit-ambient -q -o " + joint);
    ASSERT_EQ(j.code, 0) << j.out;
    const Json p = parse_json_file(joint + "/result.json")["parameters"];
    char ambient[128];
    std::snprintf(ambient, sizeof ambient, "--ambient %.17g,%.17g,%.17g", p["ambient_r"].get<double>(),
                  p["ambient_g"].get<double>(), p["ambient_b"].get<double>());
    std::vector<double> unseen;
    for (const char* name : {"001", "037", "073"})
        unseen.push_back(masked_error(sphere_scene(name), name, joint + "/material.json", ambient));
    std::sort(unseen.begin(), unseen.end());
    EXPECT_LE(unseen[1], 3 * 3e-5) << unseen[0] << " " << unseen[1] << " " << unseen[2];
}

// The ball's photographs against their calibrated lights (docs/real-data.md, "The lights'
// brightness"): fitted to 019 on the sphere of the mask, plastic predicts the other five within
// issue 16's goal (median <= 5e-5 per channel, 1.8x below the Lambertian fit of the same photo),
// and compare's brightness line finds photograph 052 darker than its light says than the others:
// for both models a best gain below 0.96 and at least 2% below each of the other four's, which lie
// within 4% of 1 (019's own light 2% brighter than the six's mean, 052's 4% darker).
TEST_F(Cli, FittedToAnotherPhotoPlasticMeetsTheGoalAndFindsTheDarkPhoto) {
    const std::string mask = diligent + "/mask.png";
    std::map<std::string, std::string> scenes;
    for (const char* name : {"001", "019", "037", "052", "073", "091"}) {
        scenes[name] = (dir / ("sphere-" + std::string(name) + ".json")).string();
        ASSERT_EQ(run("import-diligent " + diligent + " --image " + name + " --shape sphere -o " + scenes[name]).code, 0);
    }
    std::map<std::string, std::vector<double>> errors;
    std::map<std::string, double> gains;
    for (const auto& [model, flags] : {std::pair{"lambertian", "--fix ks=0"}, std::pair{"plastic", "--model plastic"}}) {
        const std::string out = (dir / model).string();
        const CliRun f = run("fit " + scenes["019"] + " " + diligent + "/019.png --target-encoding linear --mask " + mask +
                             " -q " + flags + " -o " + out);
        ASSERT_EQ(f.code, 0) << f.out;
        for (const char* name : {"001", "037", "052", "073", "091"}) {
            const std::string cmp = (dir / (std::string(model) + "-" + name)).string();
            const CliRun r = run("compare " + scenes[name] + " " + diligent + "/" + name +
                                 ".png --target-encoding linear --mask " + mask + " --material " + out +
                                 "/material.json -o " + cmp);
            ASSERT_EQ(r.code, 0) << r.out;
            const Json res = parse_json_file(cmp + "/compare.json");
            errors[model].push_back(res["error"].get<double>());
            gains[name] = res["best_gain"].get<double>();
        }
        EXPECT_LT(gains["052"], 0.96) << model;
        for (const char* name : {"001", "037", "073", "091"}) {
            EXPECT_NEAR(gains[name], 1, 0.04) << model << " " << name;
            EXPECT_LT(gains["052"], gains[name] - 0.02) << model << " " << name;
        }
        std::sort(errors[model].begin(), errors[model].end());
    }
    const double plastic = errors["plastic"][2], lambertian = errors["lambertian"][2];
    EXPECT_LE(plastic, 3 * 5e-5) << plastic;
    EXPECT_GE(lambertian / plastic, 1.8) << plastic << " " << lambertian;
}

// --view SCENE TARGET: two renders of one Phong material under different lights recover it, the
// result does not depend on the thread count, and a view's bad input names the view.
TEST_F(Cli, ViewsOfOneMaterialUnderTwoLightsRecoverIt) {
    const std::string lit = (dir / "t1.exr").string(), other = (dir / "t2.exr").string();
    const std::string scene2 = testing::write_file(dir / "scene2.json", R"({
  "camera": {"type": "perspective", "eye": [0, 0, 4], "look_at": [0, 0, 0], "fov_y_deg": 35, "width": 48, "height": 40},
  "lights": [{"type": "point", "position": [-4, 1, 2], "intensity": [10, 10, 10]}],
  "shapes": [{"type": "sphere", "center": [0, 0, 0], "radius": 1}]
})");
    ASSERT_EQ(run("render " + scene + " --material " + truth + " -o " + lit).code, 0);
    ASSERT_EQ(run("render " + scene2 + " --material " + truth + " -o " + other).code, 0);
    std::string results[2];
    for (int threads : {1, 2}) {
        const std::string out = (dir / ("fit" + std::to_string(threads))).string();
        const CliRun r = run("fit " + scene + " " + lit + " --view " + scene2 + " " + other + " --optimizer ga+bobyqa " +
                             "--generations 20 --no-profile -q --truth " + truth + " --threads " +
                             std::to_string(threads) + " -o " + out);
        ASSERT_EQ(r.code, 0) << r.out;
        const Json res = parse_json_file(out + "/result.json");
        ASSERT_EQ(res["views"].size(), 2u);
        for (const auto& [name, pct] : res["percent_error"].items()) EXPECT_LT(pct.get<double>(), 0.5) << name;
        results[threads - 1] = res["parameters"].dump();
    }
    EXPECT_EQ(results[0], results[1]);
    // A view whose target is not its camera's size, a view without the object, a capture with an
    // unknown field, SCENE without TARGET: one line, exit 2.
    const std::string small = testing::write_file(dir / "small.json", R"({
  "camera": {"type": "perspective", "eye": [0, 0, 4], "look_at": [0, 0, 0], "fov_y_deg": 35, "width": 16, "height": 16},
  "lights": [{"type": "point", "position": [3, 3, 4], "intensity": [14, 14, 14]}],
  "shapes": [{"type": "sphere", "center": [0, 0, 0], "radius": 1}]
})");
    const std::string away = testing::write_file(dir / "away.json", R"({
  "camera": {"type": "perspective", "eye": [0, 0, 4], "look_at": [0, 0, 8], "fov_y_deg": 35, "width": 48, "height": 40},
  "lights": [{"type": "point", "position": [3, 3, 4], "intensity": [14, 14, 14]}],
  "shapes": [{"type": "sphere", "center": [0, 0, 0], "radius": 1}]
})");
    const std::string bad_capture = testing::write_file(
        dir / "bad.json", R"({"views": [{"scene": "scene.json", "target": "t1.exr", "exposure": 2}]})");
    const std::string o = " -o " + (dir / "bad").string();
    const std::pair<std::string, std::string> cases[] = {
        {"fit " + scene + " " + lit + " --view " + small + " " + other + o,
         "view 2 (" + small + "): " + other + ": target is 48x40 but the camera is 16x16"},
        {"fit " + scene + " " + lit + " --view " + away + " " + other + o,
         "view 2: " + away + ": the object covers no pixel of the camera"},
        {"fit --capture " + bad_capture + o, "exposure"},
        {"fit " + scene + o, "fit: give SCENE and TARGET together"},
    };
    for (const auto& [args, want] : cases) {
        const CliRun r = run(args);
        EXPECT_EQ(r.code, 2) << args << "\n" << r.out;
        EXPECT_NE(r.out.find(want), std::string::npos) << args << "\n" << r.out;
        EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
    }
}

// --- Interruption and resumption (docs/reliability.md) ---

// Starts `matfit ARGS` in the background (output to `log`); returns its pid.
pid_t spawn(const std::string& args, const std::filesystem::path& log) {
    const pid_t pid = fork();
    if (pid == 0) {
        const std::string cmd = "exec " + std::string(MATFIT_BINARY) + " " + args + " > " + log.string() + " 2>&1";
        execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
        _exit(127);
    }
    return pid;
}

int wait_exit(pid_t pid) {
    int status = 0;
    waitpid(pid, &status, 0);
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

// Waits (up to a minute) until OUTDIR's checkpoint has reached `generation`.
bool wait_for_generation(const std::filesystem::path& outdir, int generation) {
    for (int i = 0; i < 6000; ++i) {
        const std::string text = read(outdir / "checkpoint.json");  // renamed into place: always whole
        if (!text.empty()) {
            const Json j = Json::parse(text);
            if (j.contains("ga") && j["ga"]["generation"].get<int>() >= generation) return true;
        }
        usleep(10000);
    }
    return false;
}

// What must match between an interrupted-and-resumed fit and one never stopped: everything but
// the timings and the memory.
Json comparable(const std::filesystem::path& outdir) {
    Json r = Json::parse(read(outdir / "result.json"));
    for (const char* k : {"seconds", "setup_seconds", "peak_rss_mib"}) r.erase(k);
    r["optimizer"].erase("local");  // holds seconds; its other fields are checked below
    if (r.contains("interval")) r["interval"].erase("seconds");
    return r;
}

std::string without_column(const std::string& csv, std::size_t column) {
    std::stringstream in(csv), out;
    for (std::string line; std::getline(in, line);) {
        std::stringstream cells(line);
        std::size_t c = 0;
        for (std::string cell; std::getline(cells, cell, ','); ++c)
            if (c != column) out << cell << ',';
        out << '\n';
    }
    return out.str();
}

class CliResume : public ::testing::Test {
protected:
    void SetUp() override {
        dir = testing::temp_dir();
        scene = std::string(MATFIT_SOURCE_DIR) + "/scenes/bunny/scene.json";
        target = (dir / "t.exr").string();
        ASSERT_EQ(run("render " + scene + " --material '" + kBunnyPhong + "' -o " + target).code, 0);
        args = scene + " " + target + " --optimizer ga+bobyqa --generations 150 --progress-every 0 -q";
        const CliRun r = run("fit " + args + " -o " + (dir / "full").string());
        ASSERT_EQ(r.code, 0) << r.out;
    }
    void expect_same_as_full(const std::filesystem::path& outdir) {
        EXPECT_EQ(comparable(outdir), comparable(dir / "full"));
        EXPECT_EQ(read(outdir / "material.json"), read(dir / "full" / "material.json"));
        EXPECT_EQ(without_column(read(outdir / "trace.csv"), 1), without_column(read(dir / "full" / "trace.csv"), 1));
        EXPECT_EQ(without_column(read(outdir / "history.csv"), 2),
                  without_column(read(dir / "full" / "history.csv"), 2));
    }
    std::filesystem::path dir;
    std::string scene, target, args;
};

// SIGINT or SIGTERM: the generation ends, every output is written with the best so far, exit
// 130; `fit --resume` then ends exactly as the fit that was never stopped.
TEST_F(CliResume, SignalledFitWritesTheBestSoFarAndResumesToTheSameResult) {
    for (int sig : {SIGINT, SIGTERM}) {
        const auto out = dir / ("part" + std::to_string(sig));
        const pid_t pid = spawn("fit " + args + " -o " + out.string(), dir / "part.log");
        ASSERT_TRUE(wait_for_generation(out, 5));
        kill(pid, sig);
        EXPECT_EQ(wait_exit(pid), 130) << read(dir / "part.log");
        EXPECT_NE(read(dir / "part.log").find("matfit fit --resume"), std::string::npos) << read(dir / "part.log");
        const Json part = Json::parse(read(out / "result.json"));
        EXPECT_EQ(part["stop_reason"], "interrupted");
        EXPECT_LT(part["generations"].get<int>(), 150);
        for (const char* f : {"material.json", "history.csv", "trace.csv", "best.png"})
            EXPECT_TRUE(std::filesystem::exists(out / f)) << f;
        // Not overwritten by accident; continued on request.
        const CliRun again = run("fit " + args + " -o " + out.string());
        EXPECT_EQ(again.code, 2);
        EXPECT_NE(again.out.find("holds a fit already (result.json); matfit fit --resume"), std::string::npos)
            << again.out;
        const CliRun resumed = run("fit --resume " + out.string());
        ASSERT_EQ(resumed.code, 0) << resumed.out;
        expect_same_as_full(out);
        const CliRun done = run("fit --resume " + out.string());
        EXPECT_EQ(done.code, 0);
        EXPECT_NE(done.out.find("the fit finished"), std::string::npos) << done.out;
    }
}

// SIGKILL leaves no chance to write anything: the last generation's checkpoint is what remains,
// and resuming from it still ends exactly as the uninterrupted fit.
TEST_F(CliResume, KilledFitResumesFromItsLastCheckpoint) {
    const auto out = dir / "killed";
    const pid_t pid = spawn("fit " + args + " -o " + out.string(), dir / "killed.log");
    ASSERT_TRUE(wait_for_generation(out, 5));
    kill(pid, SIGKILL);
    EXPECT_EQ(wait_exit(pid), 128 + SIGKILL);
    EXPECT_FALSE(std::filesystem::exists(out / "result.json"));
    const CliRun resumed = run("fit --resume " + out.string() + " -q");
    ASSERT_EQ(resumed.code, 0) << resumed.out;
    expect_same_as_full(out);
    // --force starts over: the same result again.
    const CliRun forced = run("fit " + args + " -o " + out.string() + " --force");
    ASSERT_EQ(forced.code, 0) << forced.out;
    expect_same_as_full(out);
}

TEST_F(Cli, ResumeRefusesWhatItCannotContinue) {
    const CliRun none = run("fit --resume " + (dir / "nothing").string());
    EXPECT_EQ(none.code, 2);
    EXPECT_NE(none.out.find("checkpoint.json: not found: nothing to resume"), std::string::npos) << none.out;
    std::filesystem::create_directories(dir / "bad");
    testing::write_file(dir / "bad" / "checkpoint.json",
                        "{\"matfit_checkpoint\": 1, \"args\": [], \"cwd\": \"/\", \"finished\": false}");
    const CliRun bad = run("fit --resume " + (dir / "bad").string());
    EXPECT_EQ(bad.code, 2);
    EXPECT_NE(bad.out.find("checkpoint.json: trace: missing required field"), std::string::npos) << bad.out;
    // A checkpoint edited by hand (one individual fewer than the population) is refused too.
    const std::string target = (dir / "t.exr").string();
    ASSERT_EQ(run("render " + scene + " --material " + truth + " -o " + target).code, 0);
    ASSERT_EQ(
        run("fit " + scene + " " + target + " --optimizer ga --generations 5 -q -o " + (dir / "edited").string()).code,
        0);
    Json c = Json::parse(read(dir / "edited" / "checkpoint.json"));
    c["finished"] = false;
    c["ga"]["genes"].erase(c["ga"]["genes"].size() - 1);
    testing::write_file(dir / "edited" / "checkpoint.json", c.dump());
    const CliRun edited = run("fit --resume " + (dir / "edited").string());
    EXPECT_EQ(edited.code, 2);
    EXPECT_NE(edited.out.find("checkpoint.json: does not fit this run"), std::string::npos) << edited.out;
    const CliRun extra = run("fit --resume " + (dir / "bad").string() + " --generations 5");
    EXPECT_EQ(extra.code, 2);
    EXPECT_NE(extra.out.find("a resumed fit takes its settings from the checkpoint"), std::string::npos) << extra.out;
}

// A study killed between fits resumes with the fits it finished: they are not run again, and the
// rows are those of a study never stopped (seconds apart).
TEST(CliStudyResume, KilledStudyResumesWithoutRerunningFinishedFits) {
    const auto dir = testing::temp_dir();
    const std::string scene = std::string(MATFIT_SOURCE_DIR) + "/scenes/bunny/scene.json";
    const std::string truth = testing::write_file(dir / "truth.json", kBunnyPhong);
    const std::string settings =
        "study " + scene + " --truth " + truth + " --sweep mutation=0.2,0.5 --repeats 2 --generations 60";
    ASSERT_EQ(run(settings + " -o " + (dir / "full").string()).code, 0);
    const auto out = dir / "part";
    const pid_t pid = spawn(settings + " -o " + out.string(), dir / "part.log");
    bool one_done = false;
    for (int i = 0; i < 6000 && !one_done; ++i, usleep(10000)) {
        const std::string text = read(out / "study-checkpoint.json");
        one_done = !text.empty() && Json::parse(text)["records"].size() >= 1;
    }
    ASSERT_TRUE(one_done);
    kill(pid, SIGKILL);
    wait_exit(pid);
    const std::size_t finished = Json::parse(read(out / "study-checkpoint.json"))["records"].size();
    ASSERT_LT(finished, 4u) << "the study ended before it could be killed";
    const CliRun refused = run(settings + " -o " + out.string());
    EXPECT_EQ(refused.code, 2);
    EXPECT_NE(refused.out.find("holds a study already; add --resume"), std::string::npos) << refused.out;
    const CliRun other = run(settings + " --seed 9 -o " + out.string() + " --resume");
    EXPECT_EQ(other.code, 2);
    EXPECT_NE(other.out.find("the study there had other settings"), std::string::npos) << other.out;
    const std::string before = read(out / "study.csv");
    const CliRun resumed = run(settings + " -o " + out.string() + " --resume");
    ASSERT_EQ(resumed.code, 0) << resumed.out;
    const std::string full = read(dir / "full" / "study.csv"), part = read(out / "study.csv");
    const std::size_t seconds = 4 + 5 + 3;  // sweep,value,repeat,seed, 5 percent errors, mean, error, evaluations
    EXPECT_EQ(without_column(part, seconds), without_column(full, seconds));
    // The finished fits' rows were kept as they were (their seconds included): not run again.
    std::stringstream kept(before);
    std::string line;
    std::getline(kept, line);  // header
    for (std::size_t k = 0; k < finished && std::getline(kept, line); ++k)
        EXPECT_NE(part.find(line), std::string::npos) << line;
}

// Every kind of bad input the issue lists: exit 2 and one line naming the file, the field or line,
// what was found and what was expected (docs/reliability.md lists them).
TEST(CliBadInput, EveryKindOfBadInputGetsOneLineAndExitTwo) {
    const auto dir = testing::temp_dir();
    const std::string ok = kScene;
    auto scene_file = [&](const std::string& name, const std::string& text) {
        return testing::write_file(dir / name, text);
    };
    auto replaced = [&](std::string text, const std::string& from, const std::string& to) {
        const auto at = text.find(from);
        EXPECT_NE(at, std::string::npos) << from;
        return text.replace(at, from.size(), to);
    };
    const std::string scene = scene_file("ok.json", ok);
    const std::string phong = R"('{"model": "phong", "kd": [0.5, 0.4, 0.3], "ks": 0.3, "b_deg": 10}')";
    ASSERT_EQ(run("render " + scene + " --material " + phong + " -o " + (dir / "t.exr").string()).code, 0);
    ASSERT_EQ(run("render " + scene + " --material " + phong + " -o " + (dir / "t.png").string()).code, 0);
    // Targets with a NaN, an infinite and a negative pixel.
    for (const auto& [name, v] : {std::pair{"nan.exr", std::nan("")}, {"inf.exr", HUGE_VAL}, {"neg.exr", -0.5}}) {
        Image img = read_image((dir / "t.exr").string());
        img.pixels[3 * (20 * 48 + 24) + 1] = static_cast<float>(v);
        write_image((dir / name).string(), img);
    }
    testing::write_file(dir / "garbage.ply", "this is not a mesh\n");
    testing::write_file(dir / "flat.obj", "v 0 0 0\nv 1 1 1\nv 2 2 2\nf 1 2 3\n");
    {
        std::ifstream in(std::string(MATFIT_SOURCE_DIR) + "/scenes/diligent-ball/001.png", std::ios::binary);
        std::string head(200, '\0');
        in.read(head.data(), 200);
        testing::write_file(dir / "cut.png", head);  // a truncated PNG
    }
    testing::write_file(dir / "fake.exr", "not an exr");
    const std::string sphere = R"({"type": "sphere", "center": [0, 0, 0], "radius": 1})";
    struct Case {
        std::string args, expected;
    };
    const std::string out = " -o " + (dir / "out").string() + " --force -q";
    const std::string target = " " + (dir / "t.exr").string();
    const std::vector<Case> cases = {
        {"render " + scene_file("m.json", "{\"camera\": {\"type\": \"perspective\",\n \"eye\": [0, 0 4]}}") +
             " --material " + phong + " -o x.png",
         "m.json: invalid JSON at line 2, column 15"},
        {"render " + scene_file("u.json", replaced(ok, "\"radius\": 1", "\"radius\": 1, \"raduis\": 2")) +
             " --material " + phong + " -o x.png",
         "u.json: shapes[0]: unknown field 'raduis'"},
        {"render " + scene_file("u2.json", replaced(ok, "\"fov_y_deg\"", "\"fov_deg\"")) + " --material " + phong +
             " -o x.png",
         "u2.json: camera.fov_y_deg: missing required field (found 'fov_deg': did you mean 'fov_y_deg'?)"},
        {"render " + scene_file("w.json", replaced(ok, "\"fov_y_deg\": 35", "\"fov_y_deg\": \"wide\"")) +
             " --material " + phong + " -o x.png",
         "w.json: camera.fov_y_deg: expected a number, found string"},
        {"render " + scene_file("nomesh.json", replaced(ok, sphere, R"({"type": "mesh", "file": "none.ply"})")) +
             " --material " + phong + " -o x.png",
         "nomesh.json: shapes[0].file: mesh file not found"},
        {"render " + scene_file("gm.json", replaced(ok, sphere, R"({"type": "mesh", "file": "garbage.ply"})")) +
             " --material " + phong + " -o x.png",
         "garbage.ply: not a PLY file: its first line is 'this is not a mesh', expected 'ply'"},
        {"render " + scene_file("flat.json", replaced(ok, sphere, R"({"type": "mesh", "file": "flat.obj"})")) +
             " --material " + phong + " -o x.png",
         "flat.obj: mesh has no non-degenerate triangles"},
        {"render " + scene_file("in.json", replaced(ok, "\"position\": [3, 3, 4]", "\"position\": [0.1, 0.2, 0]")) +
             " --material " + phong + " -o x.png",
         "in.json: lights[0]: the point light at (0.100000, 0.200000, 0.000000) is inside shapes[0]"},
        {"render " +
             scene_file("big.json", replaced(replaced(ok, "\"width\": 48", "\"width\": 16384"), "\"height\": 40",
                                             "\"height\": 16384")) +
             " --material " + phong + " -o x.png",
         "big.json: camera.width: 16384x16384 = 268435456 pixels, more than the limit of 67,108,864"},
        {"render " + scene_file("huge.json", replaced(ok, "\"shapes\"", "\"unit_mm\": 1e6, \"shapes\"")) +
             " --material '{\"preset\": \"marble\"}' -o x.png",
         "MiB), more than the limit of"},  // a sphere of 1 km radius at 1 mm spacing: the irradiance points
        {"fit " + scene + " " + (dir / "none.exr").string() + out, "none.exr: file not found"},
        {"fit " + scene + " " + (dir / "cut.png").string() + out, "cut.png: cannot read image"},
        {"fit " + scene + " " + (dir / "fake.exr").string() + out, "fake.exr: cannot read EXR"},
        {"fit " + scene + " " + (dir / "t.txt").string() + out, "unsupported image type '.txt'"},
        {"fit " + scene + " " + (dir / "nan.exr").string() + out, "nan.exr: pixel (24, 20)"},
        {"fit " + scene + " " + (dir / "inf.exr").string() + out, "inf.exr: pixel (24, 20)"},
        {"fit " + scene + " " + (dir / "neg.exr").string() + out, "neg.exr: pixel (24, 20)"},
        {"fit " + scene_file("small.json", replaced(ok, "\"width\": 48", "\"width\": 40")) + target + out,
         "t.exr: target is 48x40 but the camera is 40x40"},
        {"fit " + scene_file("away.json", replaced(ok, "\"look_at\": [0, 0, 0]", "\"look_at\": [0, 0, 8]")) + target +
             out,
         "away.json: the object covers no pixel of the camera"},
        {"render " + scene +
             " --material '{\"model\": \"dipole\", \"preset\": \"marble\", \"sigma_s\": [0, 1, 1]}' -o x.png",
         "--material: sigma_s: expected values > 0 (per mm)"},
        {"render " + scene +
             " --material '{\"model\": \"dipole\", \"preset\": \"marble\", \"sigma_a\": [1, -1, 1]}' -o x.png",
         "--material: sigma_a: expected values >= 0 (per mm)"},  // 0: a non-absorbing medium, valid
        {"render " + scene + " --material '{\"model\": \"dipole\", \"preset\": \"marble\", \"eta\": 0.9}' -o x.png",
         "--material: eta: expected a relative index of refraction in [1, 3]"},
        {"render " + scene + " --material '{\"model\": \"dipole\", \"preset\": \"marble\", \"g\": -1}' -o x.png",
         "--material: g: expected a mean cosine in (-1, 1)"},
        {"render " + scene +
             " --material '{\"model\": \"phong\", \"kd\": [0.5, 0.4, 0.3], \"ks\": 0.3, \"b_deg\": 90}' -o x.png",
         "--material: b_deg: expected a highlight angle in (0, 90) degrees"},
        {"render " + scene +
             " --material '{\"model\": \"phong\", \"kd\": [0.5, 0.4, 0.3], \"ks\": 0.3, \"b_deg\": 0}' -o x.png",
         "--material: b_deg: expected a highlight angle in (0, 90) degrees"},
        {"fit " + scene + target + out + " --fix g=1 --model dipole", "--fix: g=1: expected a mean cosine in (-1, 1)"},
        {"fit " + scene + target + out + " --fix sigma_s=0 --model dipole",
         "--fix: sigma_s_r=0: expected a scattering coefficient > 0"},
        {"fit " + scene + target + out + " --replacement -0.1",
         "--replacement: -0.1: expected a probability in [0, 1]"},
        {"fit " + scene + target + out + " --crossover 1.01", "--crossover: 1.01: expected a probability in [0, 1]"},
        {"fit " + scene + target + out + " --population 1", "--population: 1: expected at least 2 individuals"},
    };
    for (const auto& c : cases) {
        const CliRun r = run(c.args);
        EXPECT_EQ(r.code, 2) << c.args << "\n" << r.out;
        EXPECT_NE(r.out.find(c.expected), std::string::npos)
            << c.args << "\n  expected: " << c.expected << "\n  got: " << r.out;
        EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << c.args << "\n" << r.out;
        EXPECT_EQ(r.out.rfind("matfit: error: ", 0), 0u) << r.out;
    }
}

// matfit export (docs/export.md): bad input is one line and exit 2, an OUTDIR with files is kept
// unless --force, approximations are named, fit --export writes into the fit's folder.
TEST_F(Cli, ExportRefusesBadInputInOneLine) {
    const std::string out = (dir / "exp").string();
    for (const std::string& args :
         {"export " + truth + " --to pbrt -o " + out, "export " + (dir / "missing.json").string() + " --to blender -o " + out,
          "export '{\"model\": \"phong\", \"kd\": [0.5, 0.5]}' --to mitsuba3 -o " + out}) {
        const CliRun r = run(args);
        EXPECT_EQ(r.code, 2) << args << "\n" << r.out;
        EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
        EXPECT_EQ(r.out.rfind("matfit: error: ", 0), 0u) << r.out;
    }
    EXPECT_NE(run("export " + truth + " --to pbrt -o " + out).out.find("did you mean 'pbrt-v4'?"), std::string::npos);
    EXPECT_FALSE(std::filesystem::exists(out));  // nothing written for bad input

    // A scene of normal-map geometry has no surface to export.
    const std::string ball = diligent_scene("052");
    const CliRun map = run("export " + truth + " --to blender --scene " + ball + " -o " + out);
    EXPECT_EQ(map.code, 2) << map.out;
    EXPECT_NE(map.out.find("normal-map shape has no surface to export"), std::string::npos) << map.out;
}

TEST_F(Cli, ExportKeepsAFolderWithFilesUnlessForced) {
    const std::string out = (dir / "exp").string();
    const CliRun first = run("export " + truth + " --to mitsuba3 --scene " + scene + " -o " + out);
    ASSERT_EQ(first.code, 0) << first.out;
    ASSERT_TRUE(std::filesystem::exists(dir / "exp" / "scene.xml"));
    const std::string before = read(dir / "exp" / "scene.xml");
    const std::string plastic = R"('{"model": "plastic", "kd": [0.5, 0.3, 0.2], "alpha": 0.1, "eta": 1.5}')";
    const CliRun again = run("export " + plastic + " --to mitsuba3 --scene " + scene + " -o " + out);
    EXPECT_EQ(again.code, 2) << again.out;
    EXPECT_NE(again.out.find("use --force"), std::string::npos) << again.out;
    EXPECT_EQ(read(dir / "exp" / "scene.xml"), before);
    const CliRun forced = run("export " + plastic + " --to mitsuba3 --scene " + scene + " -o " + out + " --force");
    EXPECT_EQ(forced.code, 0) << forced.out;
    EXPECT_NE(read(dir / "exp" / "scene.xml").find("roughplastic"), std::string::npos);
    // Plastic is Mitsuba 3's roughplastic exactly: no warning; pbrt-v4's coateddiffuse is named.
    EXPECT_EQ(forced.out.find("warning"), std::string::npos) << forced.out;
    const CliRun pbrt = run("export " + plastic + " --to pbrt-v4 -o " + (dir / "pbrt").string());
    EXPECT_EQ(pbrt.code, 0) << pbrt.out;
    EXPECT_NE(pbrt.out.find("matfit: warning: pbrt-v4: plastic as coateddiffuse"), std::string::npos) << pbrt.out;
    EXPECT_TRUE(std::filesystem::exists(dir / "pbrt" / "material.pbrt"));
}

TEST_F(Cli, FitExportWritesEachFormatIntoTheFitsFolder) {
    const std::string target = (dir / "t.exr").string();
    ASSERT_EQ(run("render " + scene + " --material " + truth + " -o " + target).code, 0);
    const std::string out = (dir / "fit").string();
    const CliRun bad = run("fit " + scene + " " + target + " -o " + out + " --export blendr -q");
    EXPECT_EQ(bad.code, 2) << bad.out;
    EXPECT_NE(bad.out.find("--export: unknown format 'blendr'"), std::string::npos) << bad.out;
    EXPECT_FALSE(std::filesystem::exists(dir / "fit" / "result.json"));  // refused before any work
    const CliRun r = run("fit " + scene + " " + target + " -o " + out +
                         " --export blender --export mitsuba0.6 --no-profile -q");
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_TRUE(std::filesystem::exists(dir / "fit" / "blender" / "scene.py"));
    const std::string xml = read(dir / "fit" / "mitsuba0.6" / "scene.xml");
    EXPECT_NE(xml.find("<bsdf type=\"phong\" id=\"matfit\">"), std::string::npos) << xml;
    // The fitted exponent (from the fitted b) is what Mitsuba 0.6 gets.
    const Json fitted = parse_json_file((dir / "fit" / "material.json").string());
    const double b = fitted["b_deg"].get<double>();
    const double exponent = -std::log(2.0) / std::log(std::cos(b * 3.14159265358979 / 180));
    const std::string key = "name=\"exponent\" value=\"";
    const auto at = xml.find(key);
    ASSERT_NE(at, std::string::npos);
    EXPECT_NEAR(std::stod(xml.substr(at + key.size())), exponent, 1e-6 * exponent);
}

// matfit report: a fit's folder gets report.html and its images; anything else is one line, exit 2.
TEST_F(Cli, ReportOfAFitAndOfAFolderWithoutOne) {
    const std::string target = (dir / "t.exr").string();
    ASSERT_EQ(run("render " + scene + " --material " + truth + " -o " + target).code, 0);
    ASSERT_EQ(run("fit " + scene + " " + target + " --truth " + truth + " --no-profile -q -o " + (dir / "fit").string())
                  .code,
              0);
    const CliRun r = run("report " + (dir / "fit").string());
    ASSERT_EQ(r.code, 0) << r.out;
    const std::string html = read(dir / "fit" / "report.html");
    for (const char* want : {"view_1_target.png", "view_1_fit.png", "view_1_difference.png", "<svg", "kd_r", "b_deg",
                             "truth", "error %", "seed"})
        EXPECT_NE(html.find(want), std::string::npos) << want;
    EXPECT_TRUE(std::filesystem::exists(dir / "fit" / "report" / "view_1_fit.png"));
    const CliRun none = run("report " + dir.string());
    EXPECT_EQ(none.code, 2) << none.out;
    EXPECT_EQ(std::count(none.out.begin(), none.out.end(), '\n'), 1) << none.out;
    EXPECT_NE(none.out.find("holds no fit (no result.json) and no study (no summary.csv)"), std::string::npos);
}

}  // namespace matfit

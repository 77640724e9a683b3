// mksat: summed-area tables (Crow 1984), exact for integer data.
#include <cstdio>

#include <texkit/app/cli.h>
#include <texkit/app/mksat.h>

int main(int argc, char** argv)
{
    texkit::cli::Tool tool("mksat", "Build a summed-area table: S(x,y) = the sum of all "
                                    "texels at or above-left of (x,y), per channel.");
    CLI::App& app = tool.app();
    texkit::SatJob job;
    bool verify = false;
    std::string type, offset;
    app.add_option("--type", type,
                   "uint32 (exact, wrap-around; default for 8/16-bit input), "
                   "float (default for float input) or double (TIFF only)")
        ->type_name("TYPE");
    app.add_option("--offset", offset,
                   "none, or mean: subtract each channel's mean first and store it "
                   "as texkit:sat_offset (default for float tables; EXR only)")
        ->type_name("MODE");
    app.add_flag("--squared", job.squared,
                 "Add the tables of squares (channels sq.R, ...), for box variance");
    app.add_flag("--verify", verify,
                 "Report the worst relative box-sum error over 10000 random boxes "
                 "against a double computation");
    return tool.run(argc, argv, [&] {
        job.read         = tool.read_options(true);
        job.write        = tool.write_options();
        job.verify_boxes = verify ? 10000 : 0;
        // Both checked before the input is read.
        if (!type.empty())
            job.type = texkit::parse_named(texkit::sat_type_names, type, "--type");
        static constexpr texkit::Named<bool> offsets[] = { { "none", false },
                                                           { "mean", true } };
        if (!offset.empty())
            job.offset_mean = texkit::parse_named(offsets, offset, "--offset");
        job.progress       = tool.progress();
        job.notes          = tool.notes();
        texkit::SatCheck c = texkit::make_sat(tool.input(), tool.output(), job);
        if (verify) {
            char buf[160];
            std::snprintf(buf, sizeof buf,
                          "verify: worst relative box-sum error %.3g over %d random boxes",
                          c.worst_relative, c.boxes);
            tool.print(buf);
        }
    });
}

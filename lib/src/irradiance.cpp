#include "texkit/irradiance.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <fstream>
#include <functional>
#include <memory>
#include <sstream>


#include "texkit/error.h"
#include "texkit/parallel.h"
#include "texkit/pyramid.h"

namespace texkit::env {

// ---- Spherical harmonics ---------------------------------------------------

void sh_basis(int order, Vec3 d, double* out)
{
    // Real SH without the Condon-Shortley phase (R&H's signs):
    //   Y_l0 = K_l0 P_l0(z), Y_l+-m = sqrt(2) K_lm P~_lm(z) {Re, Im}(x + iy)^m
    // where P~_lm = P_lm / (1 - z^2)^(m/2), by the usual recurrences.
    // K_lm = sqrt((2l+1)/(4 pi) (l-m)!/(l+m)!), computed once (order <= 16).
    static const std::vector<double> norms = [] {
        std::vector<double> k(std::size_t(sh_count(16)));
        for (int l = 0; l <= 16; ++l)
            for (int m = 0; m <= l; ++m) {
                double ratio = 1;
                for (int f = l - m + 1; f <= l + m; ++f)
                    ratio /= f;
                k[std::size_t(l * (l + 1) + m)] = std::sqrt((2 * l + 1) / (4 * M_PI) * ratio);
            }
        return k;
    }();
    const double x = d.x, y = d.y, z = d.z;
    double re = 1, im = 0;  // (x + iy)^m
    double pmm = 1;         // P~_mm = (2m - 1)!!
    for (int m = 0; m <= order; ++m) {
        if (m > 0) {
            double r = re * x - im * y;
            im       = re * y + im * x;
            re       = r;
            pmm *= 2 * m - 1;
        }
        double p_prev = 0, p = pmm;  // P~_(l-1)m, P~_lm for l = m
        for (int l = m; l <= order; ++l) {
            if (l > m) {
                double next = ((2 * l - 1) * z * p - (l + m - 1) * p_prev) / (l - m);
                p_prev      = p;
                p           = next;
            }
            double k_lm = norms[l * (l + 1) + m];
            if (m == 0) {
                out[l * (l + 1)] = k_lm * p;
            } else {
                out[l * (l + 1) + m] = M_SQRT2 * k_lm * p * re;
                out[l * (l + 1) - m] = M_SQRT2 * k_lm * p * im;
            }
        }
    }
}

double sh_lambert(int l)
{
    if (l == 0)
        return M_PI;
    if (l == 1)
        return 2 * M_PI / 3;
    if (l % 2)
        return 0;
    // 2 pi (-1)^(l/2 - 1) / ((l + 2)(l - 1)) * l! / (2^l ((l/2)!)^2)
    double binom = 1;  // l! / ((l/2)!)^2 / 2^l, built up factor by factor
    for (int k = 1; k <= l / 2; ++k)
        binom *= double(l / 2 + k) / k / 4;
    double sign = (l / 2 - 1) % 2 ? -1 : 1;
    return 2 * M_PI * sign / ((l + 2) * (l - 1)) * binom;
}

Quadrature gauss_legendre(int n)
{
    Quadrature q;
    for (int i = 0; i < n; ++i) {
        double z = std::cos(M_PI * (i + 0.75) / (n + 0.5)), pp = 0;
        for (int it = 0; it < 100; ++it) {
            double p1 = 1, p2 = 0;
            for (int j = 1; j <= n; ++j) {
                double p3 = p2;
                p2        = p1;
                p1        = ((2 * j - 1) * z * p2 - (j - 1) * p3) / j;
            }
            pp        = n * (z * p1 - p2) / (z * z - 1);
            double dz = p1 / pp;
            z -= dz;
            if (std::fabs(dz) < 1e-15)
                break;
        }
        q.x.push_back(z);
        q.w.push_back(2 / ((1 - z * z) * pp * pp));
    }
    return q;
}

double legendre(int l, double t)
{
    double p0 = 1, p1 = t;
    if (l == 0)
        return 1;
    for (int k = 2; k <= l; ++k) {
        double p2 = ((2 * k - 1) * t * p1 - (k - 1) * p0) / k;
        p0        = p1;
        p1        = p2;
    }
    return p1;
}

double sh_phong(int l, double e)
{
    // 2 pi * integral over the hemisphere of P_l(cos t) (e+1)/(2 pi) cos^e t
    // = (e + 1) * integral_0^1 P_l(t) t^e dt, by 96-point Gauss-Legendre
    // mapped to [0, 1] (nodes computed once).
    static const Quadrature q = gauss_legendre(96);
    double sum = 0;
    for (std::size_t i = 0; i < q.x.size(); ++i) {
        double t = 0.5 * (q.x[i] + 1);
        sum += 0.5 * q.w[i] * legendre(l, t) * std::pow(t, e);
    }
    return (e + 1) * sum;
}

ShCoefficients project_sh(const Environment& env, int order)
{
    ShCoefficients sh;
    sh.order    = order;
    sh.channels = env.channels();
    const int nk = sh_count(order), nc = env.channels();
    sh.c.assign(std::size_t(nk) * nc, 0.0);
    // Per-row partial sums, added in row order: the same bytes for any
    // thread count.
    for (int i = 0; i < env.images(); ++i) {
        const int w = env.image_width(i), h = env.image_height(i);
        std::vector<double> rows(std::size_t(h) * nk * nc, 0.0);
        parallel_for(0, h, [&](int64_t y0, int64_t y1) {
            std::vector<double> y_lm(nk);
            for (int64_t y = y0; y < y1; ++y) {
                double* acc = &rows[std::size_t(y) * nk * nc];
                for (int x = 0; x < w; ++x) {
                    Environment::Texel t = env.texel(i, x, int(y));
                    if (t.omega == 0)
                        continue;
                    sh_basis(order, t.dir, y_lm.data());
                    for (int k = 0; k < nk; ++k) {
                        double b = y_lm[k] * t.omega;
                        for (int c = 0; c < nc; ++c)
                            acc[k * nc + c] += b * t.value[c];
                    }
                }
            }
        }, 4);
        for (int y = 0; y < h; ++y)
            for (std::size_t j = 0; j < sh.c.size(); ++j)
                sh.c[j] += rows[std::size_t(y) * nk * nc + j];
    }
    return sh;
}

std::string format_sh(const ShCoefficients& sh)
{
    std::string s;
    char buf[64];
    for (int l = 0; l <= sh.order; ++l)
        for (int m = -l; m <= l; ++m) {
            std::snprintf(buf, sizeof buf, "%d %d", l, m);
            s += buf;
            for (int c = 0; c < sh.channels; ++c) {
                std::snprintf(buf, sizeof buf, " %.9g",
                              sh.c[std::size_t(l * (l + 1) + m) * sh.channels + c]);
                s += buf;
            }
            s += "\n";
        }
    return s;
}

ShCoefficients parse_sh(const std::string& text, const std::string& file)
{
    std::istringstream in(text);
    std::string line;
    std::vector<std::vector<double>> rows;
    int lineno = 0;
    while (std::getline(in, line)) {
        ++lineno;
        if (line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#')
            continue;
        std::istringstream ls(line);
        long l, m;
        if (!(ls >> l >> m))
            throw Error(file, "line " + std::to_string(lineno) + ": expected 'l m values...'");
        std::vector<double> v;
        double x;
        while (ls >> x)
            v.push_back(x);
        if (!ls.eof() || v.empty())
            throw Error(file, "line " + std::to_string(lineno) + ": expected numbers after l m");
        std::size_t k = rows.size();
        long want_l   = long(std::sqrt(double(k)));
        long want_m   = long(k) - want_l * (want_l + 1);
        if (l != want_l || m != want_m)
            throw Error(file, "line " + std::to_string(lineno) + ": expected l m = "
                                  + std::to_string(want_l) + " " + std::to_string(want_m)
                                  + " (coefficients in order l = 0.., m = -l..l)");
        if (!rows.empty() && v.size() != rows[0].size())
            throw Error(file, "line " + std::to_string(lineno) + ": " + std::to_string(v.size())
                                  + " values, the first line has "
                                  + std::to_string(rows[0].size()));
        if (v.size() > 64 || l > 16)
            throw Error(file, "line " + std::to_string(lineno) + ": more than 64 values or an order above 16");
        rows.push_back(v);
    }
    int order = int(std::sqrt(double(rows.size()))) - 1;
    if (rows.empty() || sh_count(order) != int(rows.size()))
        throw Error(file, "expected (order+1)^2 coefficient lines, got "
                              + std::to_string(rows.size()));
    ShCoefficients sh;
    sh.order    = order;
    sh.channels = int(rows[0].size());
    for (auto& r : rows)
        sh.c.insert(sh.c.end(), r.begin(), r.end());
    return sh;
}

// ---- Exact convolution -------------------------------------------------------

ExactIrradiance::ExactIrradiance(const Environment& env) : channels_(env.channels())
{
    const int nc = channels_;
    std::size_t total = 0;
    for (int i = 0; i < env.images(); ++i)
        total += std::size_t(env.image_width(i)) * env.image_height(i);
    // Blocks of b x b texels: about N/b^2 whole blocks plus the ~sqrt(N)/b
    // the horizon crosses, b^2 texels each, per output texel; b ~ N^(1/6)
    // balances the two.
    const int b = std::max(4, std::min(32, int(std::lround(1.5 * std::pow(double(total), 1.0 / 6)))));
    for (int i = 0; i < env.images(); ++i) {
        const int w = env.image_width(i), h = env.image_height(i);
        for (int by = 0; by < h; by += b)
            for (int bx = 0; bx < w; bx += b) {
                Block blk;
                blk.begin  = dirs_.size();
                blk.moment = moments_.size();
                moments_.resize(moments_.size() + 3 * std::size_t(nc), 0.0);
                double cx = 0, cy = 0, cz = 0;
                for (int y = by; y < std::min(h, by + b); ++y)
                    for (int x = bx; x < std::min(w, bx + b); ++x) {
                        Environment::Texel t = env.texel(i, x, y);
                        if (t.omega == 0)
                            continue;
                        dirs_.push_back(t.dir);
                        omegas_.push_back(t.omega);
                        for (int c = 0; c < nc; ++c) {
                            double wt = t.omega * t.value[c];
                            weights_.push_back(wt);
                            moments_[blk.moment + 3 * c] += wt * t.dir.x;
                            moments_[blk.moment + 3 * c + 1] += wt * t.dir.y;
                            moments_[blk.moment + 3 * c + 2] += wt * t.dir.z;
                        }
                        cx += t.omega * t.dir.x;
                        cy += t.omega * t.dir.y;
                        cz += t.omega * t.dir.z;
                    }
                blk.end = dirs_.size();
                if (blk.end == blk.begin) {
                    moments_.resize(blk.moment);
                    continue;
                }
                blk.centre = normalize({ float(cx), float(cy), float(cz) });
                float min_cos = 1;
                for (std::size_t k = blk.begin; k < blk.end; ++k)
                    min_cos = std::min(min_cos, dot(dirs_[k], blk.centre));
                min_cos        = std::max(-1.0f, std::min(1.0f, min_cos));
                blk.sin_radius = std::sqrt(1 - min_cos * min_cos) + 1e-5f;
                blk.radius     = std::asin(std::min(1.0f, blk.sin_radius));
                if (min_cos < 0)  // wider than a hemisphere: always texel by texel
                    blk.sin_radius = 2;
                blocks_.push_back(blk);
            }
    }
}

void ExactIrradiance::irradiance(Vec3 n, double* out) const
{
    const int nc = channels_;
    for (int c = 0; c < nc; ++c)
        out[c] = 0;
    const double nx = n.x, ny = n.y, nz = n.z;
    for (const Block& blk : blocks_) {
        float t = dot(n, blk.centre);
        if (t >= blk.sin_radius) {  // all above the horizon: linear
            const double* m = &moments_[blk.moment];
            for (int c = 0; c < nc; ++c)
                out[c] += nx * m[3 * c] + ny * m[3 * c + 1] + nz * m[3 * c + 2];
        } else if (t > -blk.sin_radius) {  // the horizon crosses it
            for (std::size_t k = blk.begin; k < blk.end; ++k) {
                const Vec3& d = dirs_[k];
                double cosine = nx * d.x + ny * d.y + nz * d.z;
                if (cosine <= 0)
                    continue;
                const double* wt = &weights_[k * nc];
                for (int c = 0; c < nc; ++c)
                    out[c] += cosine * wt[c];
            }
        }
    }
}

// Sums weight(r.w) L omega (into sum) and weight(r.w) omega (into *wsum)
// over the texels above the horizon of r, skipping blocks whose largest
// possible cosine gives less than 1e-12 of weight(1) (weight grows with the
// cosine).
template<class Weight>
void ExactIrradiance::lobe_sum(Vec3 r, Weight weight, double* sum, double* wsum) const
{
    const int nc = channels_;
    for (int c = 0; c < nc; ++c)
        sum[c] = 0;
    *wsum = 0;
    const double negligible = 1e-12 * weight(1.0);
    for (const Block& blk : blocks_) {
        if (blk.sin_radius < 1) {
            double a   = std::acos(std::max(-1.0f, std::min(1.0f, dot(r, blk.centre))));
            double rad = blk.radius;
            if (a - rad > M_PI / 2 || weight(std::cos(std::max(0.0, a - rad))) < negligible)
                continue;
        }
        for (std::size_t k = blk.begin; k < blk.end; ++k) {
            const Vec3& d = dirs_[k];
            double cosine = double(r.x) * d.x + double(r.y) * d.y + double(r.z) * d.z;
            if (cosine <= 0)
                continue;
            double w         = weight(cosine);
            const double* wt = &weights_[k * nc];
            for (int c = 0; c < nc; ++c)
                sum[c] += w * wt[c];
            *wsum += w * omegas_[k];
        }
    }
}

void ExactIrradiance::phong(Vec3 r, double e, double* out) const
{
    double wsum;
    lobe_sum(r, [e](double c) { return std::pow(c, e); }, out, &wsum);
}

void ExactIrradiance::ggx(Vec3 r, double alpha, double* out) const
{
    // Weight of a direction at cosine c from r: c * D(h), (n.h)^2 = (1+c)/2.
    const double a2 = alpha * alpha;
    double wsum;
    lobe_sum(r, [a2](double c) {
        double nh2 = 0.5 * (1 + c), q = nh2 * (a2 - 1) + 1;
        return c * a2 / (M_PI * q * q);
    }, out, &wsum);
    for (int c = 0; c < channels_; ++c)
        out[c] = wsum > 0 ? out[c] / wsum : 0;
}

// ---- The tool's job ----------------------------------------------------------

namespace {

// Images of `layout` whose texels hold f(direction of the texel centre).
template<class F>
std::vector<Image> evaluate_map(const Image& proto, Layout layout, Convention conv, int w,
                                int h, const Progress& progress, F f)
{
    const CubeFrame& cf = cube_frame(conv);
    std::vector<Image> out;
    if (layout == Layout::latlong) {
        out.push_back(like_for_writing(proto, w, h));
        TexelGrid gu = texel_grid(cf.centres_on_edges, w), gv = texel_grid(cf.centres_on_edges, h);
        Image& img = out[0];
        parallel_for(0, h, [&](int64_t y0, int64_t y1) {
            for (int64_t y = y0; y < y1; ++y)
                for (int x = 0; x < w; ++x)
                    f(normalize(latlong_direction(Projection::equirect, gu.param(x),
                                                  gv.param(float(y)))),
                      img.at(x, int(y)));
        }, 1, progress);
        return out;
    }
    TexelGrid g = texel_grid(cf.centres_on_edges, w);
    for (int face = 0; face < 6; ++face)
        out.push_back(like_for_writing(proto, w, w));
    parallel_for(0, int64_t(6) * w, [&](int64_t r0, int64_t r1) {
        for (int64_t r = r0; r < r1; ++r) {
            int face = int(r / w), y = int(r % w);
            for (int x = 0; x < w; ++x)
                f(normalize(face_direction(cf, face, g.param(x), g.param(y))),
                  out[std::size_t(face)].at(x, y));
        }
    }, 1, progress);
    return out;
}

// The whole file, refused past 16 MiB (read no further than that).
std::string read_text_file(const std::string& path)
{
    const std::size_t cap = 16u << 20;
    note_input_file(path);
    std::ifstream in(path == "-" ? "/dev/stdin" : path, std::ios::binary);
    if (!in)
        throw Error(path, "cannot read: " + std::string(std::strerror(errno)));
    std::string text(cap + 1, '\0');
    in.read(&text[0], std::streamsize(text.size()));
    text.resize(std::size_t(in.gcount()));
    if (text.size() > cap)
        throw Error(path, "is larger than 16 MiB; not an SH coefficient file");
    return text;
}

}  // namespace

namespace {

// scale * sum over l, m of kernel_l L_lm Y_lm(n), per channel.
class ShMap {
public:
    ShMap(const ShCoefficients& sh, const std::vector<double>& kernel) : order_(sh.order),
                                                                         nc_(sh.channels)
    {
        e_lm_.resize(sh.c.size());
        for (int l = 0; l <= order_; ++l)
            for (int m = -l; m <= l; ++m)
                for (int c = 0; c < nc_; ++c) {
                    std::size_t k = std::size_t(l * (l + 1) + m) * nc_ + c;
                    e_lm_[k]      = kernel[std::size_t(l)] * sh.c[k];
                }
    }
    void operator()(Vec3 n, double* out) const
    {
        double y_lm[17 * 17];
        sh_basis(order_, n, y_lm);
        for (int c = 0; c < nc_; ++c) {
            double v = 0;
            for (int k = 0; k < sh_count(order_); ++k)
                v += e_lm_[std::size_t(k) * nc_ + c] * y_lm[k];
            out[c] = v;
        }
    }

private:
    int order_, nc_;
    std::vector<double> e_lm_;
};

using Lobe = std::function<void(Vec3, double*)>;

// A unit sphere seen orthographically along -view: per pixel its normal,
// or zero outside the disc.
Image sphere_normals(int size)
{
    Image n(size, size, 3);
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) {
            double a = 2 * (x + 0.5) / size - 1, b = 1 - 2 * (y + 0.5) / size;
            double r2 = a * a + b * b;
            float* p  = n.at(x, y);
            if (r2 < 1) {
                p[0] = float(a);
                p[1] = float(b);
                p[2] = float(std::sqrt(1 - r2));
            } else {
                p[0] = p[1] = p[2] = 0;
            }
        }
    return n;
}

}  // namespace

IrradianceReport diffuse_convolve(const std::string& input, const std::string& output,
                                  const IrradianceJob& asked)
{
    IrradianceJob job = asked;  // the convention may come from the input
    IrradianceReport rep;
    OutputGroup outputs;
    Layout out_layout = output_layout(output, job.out_layout);
    if (job.sh_out == "-" && output == "-")
        throw usage_error("--sh-out - and -o - cannot both be standard output");
    if (job.order < 0 || job.order > 16)
        throw usage_error("--order must be 0 to 16");
    const bool phong = job.phong > 0, ggx = job.ggx >= 0;
    if (job.phong < 0 || job.phong > 1e6)
        throw usage_error("--phong takes an exponent from 0 to 1e6");
    if (ggx && (job.ggx > 1 || job.ggx < 0.03))
        throw usage_error("--ggx takes a roughness from 0.03 to 1");
    if (phong && ggx)
        throw usage_error("--phong and --ggx are two specular lobes; choose one");
    if ((phong || ggx) && job.irradiance && job.shade.empty())
        throw usage_error("--irradiance is for the diffuse map; the specular lobes are "
                          "normalised radiance");
    if (job.mips && (phong || ggx || !job.shade.empty()))
        throw usage_error("--mips makes its own GGX roughnesses; it takes no --phong, "
                          "--ggx or --shade");
    if (job.mips && out_layout != Layout::latlong && out_layout != Layout::vstrip)
        throw usage_error("--mips writes a lat-long or a vstrip MIP chain");
    if (job.mips) {
        std::string fmt = output_format_name(output, job.write.format);
        if (fmt != "openexr" && fmt != "tiff")
            throw usage_error("--mips writes a MIP-mapped texture: .exr, .tx or .tif (or "
                              "--format exr|tif); '" + output + "' is " + fmt);
    }
    if (!job.sh_in.empty() && (ggx || job.mips))
        throw usage_error("--ggx and --mips need an environment image, not --sh-in");
    const int w = out_layout == Layout::latlong ? job.width : job.face_size;
    const int h = out_layout == Layout::latlong ? job.width / 2 : job.face_size;
    if (w < 1 || h < 1)
        throw usage_error("the output size must be at least 2x1 (lat-long) or 1 (faces)");

    ShCoefficients sh;
    Image proto;
    std::unique_ptr<Environment> env;
    std::unique_ptr<ExactIrradiance> exact;
    if (!job.sh_in.empty()) {
        sh    = parse_sh(read_text_file(job.sh_in), job.sh_in);
        proto = Image(0, 0, sh.channels);
    } else {
        ReadOptions ro = job.read;
        ro.progress    = part(job.progress, 0, 0.1);
        env = std::make_unique<Environment>(read_environment(
            input, job.in_layout, job.convention, Projection::equirect, ro,
            &rep.input_layout, !job.convention_given));
        proto = env->proto();
        for (int i = 0; i < env->images(); ++i)
            rep.texels += env->image_width(i) * env->image_height(i);
        if (job.method == IrradianceMethod::exact || ggx)  // --mips builds its own per level
            exact = std::make_unique<ExactIrradiance>(*env);
        if (job.method == IrradianceMethod::sh || !job.sh_out.empty())
            sh = project_sh(*env, job.order);
    }
    const int nc = proto.channels;
    if (nc < 1 || nc > 64)
        throw Error(job.sh_in.empty() ? input : job.sh_in, "needs 1 to 64 channels");
    if (!job.shade.empty() && job.shade == "sphere")
        check_output_budget(uint64_t(job.shade_size) * job.shade_size, nc, job.read.limits);
    else if (job.shade.empty())
        check_output_budget(out_layout == Layout::latlong ? uint64_t(w) * h : 6 * uint64_t(w) * w,
                            nc, job.read.limits);
    proto.alpha_channel = -1;  // every channel is convolved alike
    if (proto.channel_names.size() != std::size_t(nc))
        proto.channel_names = default_channel_names(nc);

    // The lobes, each a function of a unit direction.
    // SH for the sh method (and --sh-in); GGX is always exact.
    const bool use_sh = job.method == IrradianceMethod::sh || !job.sh_in.empty();
    std::unique_ptr<ShMap> sh_diffuse, sh_phong_map;
    const double diffuse_scale = job.irradiance ? 1.0 : 1 / M_PI;
    if (use_sh) {
        std::vector<double> kd(std::size_t(sh.order) + 1), kp(kd.size());
        for (int l = 0; l <= sh.order; ++l) {
            kd[std::size_t(l)] = sh_lambert(l) * diffuse_scale;
            kp[std::size_t(l)] = phong ? sh_phong(l, job.phong) : 0;  // normalised
        }
        sh_diffuse   = std::make_unique<ShMap>(sh, kd);
        sh_phong_map = std::make_unique<ShMap>(sh, kp);
    }
    Lobe diffuse = [&](Vec3 n, double* out) {
        if (use_sh) {
            (*sh_diffuse)(n, out);
            return;
        }
        exact->irradiance(n, out);
        for (int c = 0; c < nc; ++c)
            out[c] *= diffuse_scale;
    };
    Lobe specular;
    if (phong)
        specular = [&](Vec3 r, double* out) {
            if (use_sh) {
                (*sh_phong_map)(r, out);
                return;
            }
            exact->phong(r, job.phong, out);
            for (int c = 0; c < nc; ++c)
                out[c] *= (job.phong + 1) / (2 * M_PI);
        };
    else if (ggx)
        specular = [&](Vec3 r, double* out) {
            exact->ggx(r, job.ggx * job.ggx, out);
        };
    auto to_floats = [&](const Lobe& lobe) {
        return [&, lobe](Vec3 n, float* px) {
            double v[64];
            lobe(n, v);
            for (int c = 0; c < nc; ++c)
                px[c] = float(v[c]);
        };
    };

    if (job.mips) {
        // Level k at roughness k/(levels-1): level 0 the environment itself
        // (area-filtered), the others the GGX prefilter of the input
        // area-averaged to four times the level's resolution (the lobe is
        // wider than those texels: roughness >= 1/(levels-1)).
        std::vector<Image> levels;
        const std::vector<std::pair<int, int>> sizes = mip_sizes(w, h);
        const int n_levels = int(sizes.size());
        // Each level's share of the bar: its texels times the texels of the
        // lat-long it integrates over (level 0: ~16 samples a texel).
        std::vector<double> cost(std::size_t(n_levels) + 1, 0);
        for (int k = 0; k < n_levels; ++k) {
            double t = double(sizes[std::size_t(k)].first) * sizes[std::size_t(k)].second;
            double iw = std::max(32, 4 * std::max(sizes[std::size_t(k)].first,
                                                  sizes[std::size_t(k)].second));
            cost[std::size_t(k) + 1] = cost[std::size_t(k)] + t * (k == 0 ? 16 : iw * iw / 2);
        }
        for (int k = 0; k < n_levels; ++k) {
            int sw = sizes[std::size_t(k)].first, sh_ = sizes[std::size_t(k)].second;
            const Progress level_progress
                = part(job.progress, 0.1 + 0.8 * cost[std::size_t(k)] / cost.back(),
                       0.1 + 0.8 * cost[std::size_t(k) + 1] / cost.back());
            std::vector<Image> faces;
            if (k == 0) {
                if (out_layout == Layout::latlong)
                    faces.push_back(render_latlong(*env, job.convention, Projection::equirect,
                                                   sw, sh_, 0, level_progress));
                else
                    faces = render_cube(*env, job.convention, sw, 0, level_progress);
            } else {
                double rough = double(k) / (n_levels - 1);
                int iw       = std::max(32, 4 * std::max(sw, sh_));
                Environment small({ render_latlong(*env, job.convention, Projection::equirect,
                                                   iw, iw / 2, 0) },
                                  Layout::latlong, job.convention, Projection::equirect, input);
                ExactIrradiance ex(small);
                faces = evaluate_map(proto, out_layout, job.convention, sw, sh_, level_progress,
                                     [&](Vec3 r, float* px) {
                                         double v[64];
                                         ex.ggx(r, rough * rough, v);
                                         for (int c = 0; c < nc; ++c)
                                             px[c] = float(v[c]);
                                     });
            }
            levels.push_back(out_layout == Layout::latlong
                                 ? std::move(faces[0])
                                 : cube_image(faces, Layout::vstrip, job.convention));
        }
        if (out_layout == Layout::vstrip) {
            // The file's chain goes on below 1x6 (1x3, 1x1): not cube maps,
            // the area average of the level above, so the file is complete.
            std::vector<std::pair<int, int>> all = mip_sizes(w, 6 * w);
            for (std::size_t k = levels.size(); k < all.size(); ++k)
                levels.push_back(resample(levels.back(), all[k].first, all[k].second,
                                          Filter::box, { Wrap::clamp, Wrap::clamp }));
        }
        // Every level's roughness (the vstrip's tail below 1x6 keeps the
        // last cube level's): in EXR, whose MIP levels share one header, as
        // one list on it; in TIFF, each level's own in its description.
        std::vector<float> roughness;
        for (std::size_t k = 0; k < levels.size(); ++k)
            roughness.push_back(float(std::min<std::size_t>(k, std::size_t(n_levels - 1)))
                                / float(std::max(1, n_levels - 1)));
        const std::string format = output_format_name(output, job.write.format);
        for (std::size_t k = 0; k < levels.size(); ++k) {
            Metadata& md = levels[k].metadata;
            md.strings.erase("texkit:roughness");
            md.strings["textureformat"] = out_layout == Layout::latlong ? "LatLong Environment"
                                                                        : "Plain Texture";
            md.strings["wrapmodes"] = out_layout == Layout::latlong ? "periodic,clamp"
                                                                    : "clamp,clamp";
            if (format == "tiff") {
                char text[48];
                std::snprintf(text, sizeof text, "texkit:roughness=%g", double(roughness[k]));
                md.strings["ImageDescription"] = text;
            }
        }
        if (format == "openexr")
            levels[0].metadata.floats["texkit:roughness"] = roughness;
        tag_envmap(levels[0], out_layout, job.convention, Projection::equirect, format);
        WriteOptions wo = job.write;
        wo.progress     = part(job.progress, 0.9, 1);
        if (wo.tile_width <= 0)
            wo.tile_width = wo.tile_height = 64;
        write_mipmap(output, levels, wo);
    } else if (!job.shade.empty()) {
        // I = kd D(N) + ks S(R), R the view vector reflected about N.
        Image normals = job.shade == "sphere"
                            ? sphere_normals(job.shade_size)
                            : read_image(job.shade, [&] {
                                  ReadOptions r = job.read;
                                  r.data        = true;
                                  r.progress    = part(job.progress, 0.1, 0.15);
                                  return r;
                              }());
        if (normals.channels < 3)
            throw Error(job.shade, "a normal image needs 3 channels (x, y, z)");
        const bool unorm = is_integer(normals.source_format);  // n * 0.5 + 0.5
        Image views;
        if (!job.view_image.empty()) {
            ReadOptions r = job.read;
            r.data        = true;
            views         = read_image(job.view_image, r);
            if (views.width != normals.width || views.height != normals.height
                || views.channels < 3)
                throw Error(job.view_image, "a view image must be " + std::to_string(normals.width)
                                                + "x" + std::to_string(normals.height)
                                                + " with 3 channels, like the normals");
        }
        const bool views_unorm = !views.empty() && is_integer(views.source_format);
        Image out        = like_for_writing(proto, normals.width, normals.height);
        parallel_for(0, normals.height, [&](int64_t y0, int64_t y1) {
            double d[64], s[64];
            Vec3 v = normalize(job.view);
            for (int64_t y = y0; y < y1; ++y)
                for (int x = 0; x < normals.width; ++x) {
                    const float* p = normals.at(x, int(y));
                    Vec3 n{ p[0], p[1], p[2] };
                    if (unorm)
                        n = { 2 * p[0] - 1, 2 * p[1] - 1, 2 * p[2] - 1 };
                    float* o = out.at(x, int(y));
                    if (length(n) < 0.5f) {  // background
                        std::fill_n(o, nc, 0.0f);
                        continue;
                    }
                    n = normalize(n);
                    diffuse(n, d);
                    if (!views.empty()) {
                        const float* q = views.at(x, int(y));
                        Vec3 vv{ q[0], q[1], q[2] };
                        if (views_unorm)
                            vv = { 2 * q[0] - 1, 2 * q[1] - 1, 2 * q[2] - 1 };
                        v = normalize(vv);
                    }
                    if (specular) {
                        Vec3 r = normalize(2 * dot(n, v) * n - v);
                        specular(r, s);
                    }
                    for (int c = 0; c < nc; ++c)
                        o[c] = float(job.kd * d[c] + (specular ? job.ks * s[c] : 0));
                }
        }, 1, part(job.progress, 0.15, 0.9));
        WriteOptions wo = job.write;
        wo.progress     = part(job.progress, 0.9, 1);
        write_image(output, out, wo);
    } else {
        std::vector<Image> images = evaluate_map(proto, out_layout, job.convention, w, h,
                                                 part(job.progress, 0.1, 0.9),
                                                 to_floats(specular ? specular : diffuse));
        WriteOptions wo = job.write;
        wo.progress     = part(job.progress, 0.9, 1);
        write_environment(output, std::move(images), out_layout, job.convention,
                          Projection::equirect, wo);
    }
    report(job.progress, 1.0);
    if (!job.sh_out.empty())
        write_text(job.sh_out, format_sh(sh));
    outputs.publish();  // both outputs or neither
    return rep;
}

}  // namespace texkit::env

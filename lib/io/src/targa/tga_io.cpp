#include "targa/tga_io.h"

#include <algorithm>
#include <cstdint>

#include "texkit/core/error.h"

namespace texkit::detail {

namespace {

uint16_t le16(const unsigned char* p)
{
    return uint16_t(p[0] | p[1] << 8);
}
uint32_t le32(const unsigned char* p)
{
    return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
}

class TgaReader : public codec::Reader {
public:
    TgaReader(const std::string& path, std::vector<unsigned char> file, std::size_t data,
              int bytes, bool rle, bool top_down)
        : path_(path), file_(std::move(file)), data_(data), bytes_(bytes), rle_(rle),
          top_down_(top_down)
    {
        const int channels = bytes;
        h_.width           = le16(&file_[12]);
        h_.height          = le16(&file_[14]);
        h_.channels        = channels;
        h_.format          = DataFormat::uint8;
        h_.channel_names   = default_channel_names(channels);
        h_.alpha_channel   = channels == 4 ? 3 : -1;
        h_.format_name     = "targa";
    }
    const codec::Header& header() const override { return h_; }

    // The caller has checked the size against the limits.
    void read(float* dst) override
    {
        const std::size_t w = std::size_t(h_.width), h = std::size_t(h_.height);
        const std::size_t n = w * h, px = std::size_t(bytes_);
        std::vector<unsigned char> stored(n * px); // file order: BGR(A), rows as stored
        std::size_t pos = data_;
        if (!rle_) {
            if (file_.size() - pos < stored.size())
                throw Error(path_, "not a readable Targa: the file ends early (truncated)");
            std::copy_n(file_.begin() + std::ptrdiff_t(pos), stored.size(), stored.begin());
        } else {
            std::size_t done = 0; // pixels
            while (done < n) {
                if (pos >= file_.size())
                    throw Error(path_, "not a readable Targa: the file ends early (truncated)");
                const unsigned char head = file_[pos++];
                const std::size_t count  = std::min<std::size_t>((head & 0x7f) + 1u, n - done);
                const std::size_t need   = head & 0x80 ? px : count * px;
                if (file_.size() - pos < need)
                    throw Error(path_, "not a readable Targa: the file ends early (truncated)");
                for (std::size_t k = 0; k < count; ++k)
                    std::copy_n(file_.begin()
                                    + std::ptrdiff_t(pos + (head & 0x80 ? 0 : k * px)),
                                px, stored.begin() + std::ptrdiff_t((done + k) * px));
                pos += head & 0x80 ? px : ((head & 0x7f) + 1u) * px;
                done += count;
            }
        }
        for (std::size_t y = 0; y < h; ++y) {
            const unsigned char* row = stored.data() + (top_down_ ? y : h - 1 - y) * w * px;
            float* out               = dst + y * w * px;
            for (std::size_t x = 0; x < w; ++x, row += px, out += px) {
                if (px >= 3) { // BGR(A) to RGB(A)
                    out[0] = float(row[2]) * (1.0f / 255.0f);
                    out[1] = float(row[1]) * (1.0f / 255.0f);
                    out[2] = float(row[0]) * (1.0f / 255.0f);
                    if (px == 4)
                        out[3] = float(row[3]) * (1.0f / 255.0f);
                } else {
                    out[0] = float(row[0]) * (1.0f / 255.0f);
                }
            }
        }
    }

private:
    std::string path_;
    std::vector<unsigned char> file_;
    std::size_t data_;
    int bytes_;
    bool rle_, top_down_;
    codec::Header h_;
};

} // namespace

std::unique_ptr<codec::Reader> open_tga(const std::string& path, std::vector<unsigned char> f)
{
    if (f.size() < 18)
        return nullptr;
    const int type = f[2], bpp = f[16], attr = f[17], alpha_bits = attr & 0x0f;
    const int width = le16(&f[12]), height = le16(&f[14]);
    const bool grey = type == 3 || type == 11, colour = type == 2 || type == 10;
    if (f[1] != 0 || !(grey || colour) || width == 0 || height == 0 || (attr & 0x10)
        || (attr & 0xc0))
        return nullptr; // colour-mapped, right to left, interleaved: OIIO's
    if (!((grey && bpp == 8 && alpha_bits == 0) || (colour && bpp == 24 && alpha_bits == 0)
          || (colour && bpp == 32 && alpha_bits == 8)))
        return nullptr;
    // TGA 2.0's footer: an extension area that says more than "alpha
    // present" (3), or a gamma, is OIIO's to read.
    static const char signature[] = "TRUEVISION-XFILE.";
    if (f.size() >= 18 + 26 && std::equal(signature, signature + 18, f.end() - 18)) {
        const uint32_t ext = le32(&f[f.size() - 26]);
        if (ext != 0) {
            if (ext < 18 || ext > f.size() - 26 || f.size() - 26 - ext < 495)
                return nullptr;
            const unsigned char* e = f.data() + ext;
            if (le16(e) < 495 || le16(e + 480) != 0 || (bpp == 32 && e[494] != 3))
                return nullptr;
        }
    }
    const std::size_t data = 18 + std::size_t(f[0]); // after the image ID
    if (data > f.size())
        throw Error(path, "not a readable Targa: the file ends early (truncated)");
    return std::make_unique<TgaReader>(path, std::move(f), data, bpp / 8, type >= 9,
                                       (attr & 0x20) != 0);
}

} // namespace texkit::detail

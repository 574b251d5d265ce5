#include "shearcell/core/grains.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace shearcell {

const char* role_name(Role r) {
    switch (r) {
        case Role::free: return "free";
        case Role::fixed: return "fixed";
        case Role::driven: return "driven";
    }
    return "unknown";
}

void Grains::resize(std::size_t n) {
    const auto cols = static_cast<Eigen::Index>(n);
    x.setZero(3, cols);
    v.setZero(3, cols);
    a.setZero(3, cols);
    f.setZero(3, cols);
    image.setZero(3, cols);
    role.assign(n, Role::free);
    id.resize(n);
    std::iota(id.begin(), id.end(), std::int64_t{0});
    type.assign(n, 1);
}

namespace {
template <class M>
void permute_columns(M& m, const std::vector<std::size_t>& order) {
    M out(m.rows(), m.cols());
    for (std::size_t k = 0; k < order.size(); ++k)
        out.col(static_cast<Eigen::Index>(k)) = m.col(static_cast<Eigen::Index>(order[k]));
    m.swap(out);
}
template <class T>
void permute_vector(std::vector<T>& vec, const std::vector<std::size_t>& order) {
    std::vector<T> out(vec.size());
    for (std::size_t k = 0; k < order.size(); ++k) out[k] = vec[order[k]];
    vec.swap(out);
}
}  // namespace

void Grains::permute(const std::vector<std::size_t>& order) {
    permute_columns(x, order);
    permute_columns(v, order);
    permute_columns(a, order);
    permute_columns(f, order);
    permute_columns(image, order);
    permute_vector(role, order);
    permute_vector(id, order);
    permute_vector(type, order);
}

std::vector<std::size_t> Grains::id_order() const {
    std::vector<std::size_t> order(size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::sort(order.begin(), order.end(), [this](std::size_t p, std::size_t q) { return id[p] < id[q]; });
    return order;
}

void wrap_positions(Grains& g, const Box& box) {
    const Eigen::Vector3d len = box.length();
    for (Eigen::Index i = 0; i < g.cols(); ++i)
        for (int a = 0; a < 3; ++a) {
            if (!box.periodic[static_cast<std::size_t>(a)]) continue;
            double& x = g.x(a, i);
            int& image = g.image(a, i);
            const double shift = std::floor((x - box.lo[a]) / len[a]);
            if (shift != 0.0) {
                x -= shift * len[a];
                image += static_cast<int>(shift);
            }
            // The division and the subtraction round: a grain a hair outside can
            // land on hi, or just below lo. One more image step fixes either,
            // keeping x + image * L unchanged.
            if (x >= box.hi[a]) {
                x -= len[a];
                ++image;
            } else if (x < box.lo[a]) {
                x += len[a];
                --image;
            }
        }
}

std::size_t Grains::count(Role r) const {
    return static_cast<std::size_t>(std::count(role.begin(), role.end(), r));
}

Box enclosing_box(const Grains& g, const Box& box, double margin) {
    Box out = box;
    for (int a = 0; a < 3; ++a) {
        if (box.periodic[static_cast<std::size_t>(a)] || g.cols() == 0) continue;
        out.lo[a] = std::min(box.lo[a], g.x.row(a).minCoeff() - margin);
        out.hi[a] = std::max(box.hi[a], g.x.row(a).maxCoeff() + margin);
    }
    return out;
}

}  // namespace shearcell

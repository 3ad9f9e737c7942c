// CGAL peer for scripts/compare/delaunay3.sh, run on the same points as Quarry:
//   cgal_peer delaunay3 INPUT [RUNS]   Delaunay_triangulation_3 (range insertion, CGAL's
//                                      own spatial sort), one thread
//   cgal_peer afsr INPUT [RUNS]        advancing-front surface reconstruction
//                                      (Cohen-Steiner and Da 2004)
// INPUT holds "x y z" lines (',' or ';' also separate; '#' lines are skipped). Prints one
// line per run: wall seconds, CPU seconds, points, cells or facets.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Advancing_front_surface_reconstruction.h>
#include <CGAL/Delaunay_triangulation_3.h>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

typedef CGAL::Exact_predicates_inexact_constructions_kernel K;
typedef CGAL::Delaunay_triangulation_3<K> DT;
typedef K::Point_3 P;

int main(int argc, char** argv) {
    if (argc < 3) {
        std::cerr << "usage: cgal_peer delaunay3|afsr INPUT [RUNS]\n";
        return 2;
    }
    std::string mode = argv[1];
    int runs = argc > 3 ? std::atoi(argv[3]) : 1;
    std::vector<P> pts;
    std::ifstream in(argv[2]);
    std::string line;
    while (std::getline(in, line)) {
        if (line.empty() || line[0] == '#') continue;
        for (char& c : line) if (c == ',' || c == ';') c = ' ';
        std::istringstream s(line);
        double x, y, z;
        if (s >> x >> y >> z) pts.emplace_back(x, y, z);
    }
    for (int r = 0; r < runs; r++) {
        auto t0 = std::chrono::steady_clock::now();
        std::clock_t c0 = std::clock();
        std::size_t count = 0;
        if (mode == "afsr") {
            std::vector<std::array<std::size_t, 3>> facets;
            CGAL::advancing_front_surface_reconstruction(pts.begin(), pts.end(), std::back_inserter(facets));
            count = facets.size();
        } else {
            DT dt(pts.begin(), pts.end());
            count = dt.number_of_finite_cells();
        }
        double cpu = double(std::clock() - c0) / CLOCKS_PER_SEC;
        double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        std::printf("cgal %s %.4f s  cpu %.4f s  points %zu  %s %zu\n", mode.c_str(), wall, cpu, pts.size(),
                    mode == "afsr" ? "facets" : "tets", count);
    }
    return 0;
}

# common/mcap: MCAP recordings (writer and reader), ours because no MCAP library is packaged in
# Debian 12 (see include/neuroservo/mcap/mcap.hpp). zstd and LZ4 (frame format) are Debian's.
find_package(ZLIB REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
neuroservo_library(mcap SOURCES src/common.cpp src/writer.cpp src/reader.cpp
                   PRIVATE_DEPS ZLIB::ZLIB PkgConfig::ZSTD PkgConfig::LZ4)

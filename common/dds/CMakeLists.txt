# common/dds: the RAII layer over Fast DDS 2.9 (the only code that includes Fast DDS headers).
# DDS Security's refusals are explained with OpenSSL (libssl-dev), which Fast DDS's security
# plugins use too.
find_package(OpenSSL REQUIRED)
# Its default profiles are deploy/fastdds/profiles.xml of the neuroservo home (common/io).
neuroservo_library(dds SOURCES src/node.cpp src/raw.cpp src/security.cpp DEPS fastrtps fastcdr Threads::Threads
                   PRIVATE_DEPS neuroservo::io OpenSSL::Crypto)

#include "texkit/texkit.h"

namespace texkit {

const char* version()
{
    return TEXKIT_VERSION;
}

} // namespace texkit

/* {{ comment }}
   {{ name }}: {{ doc }}.
   The instance struct comes from the header Automation Studio generates from {{ library }}.fun;
   members are accessed by name (inst->Member), never by layout. */

#include <bur/plctypes.h>
#ifdef __cplusplus
	extern "C" {
#endif
	#include "{{ library }}.h"
#ifdef __cplusplus
	};
#endif

void {{ name }}(struct {{ name }}* inst)
{
{{ body }}
}

void ring_push(int v);
int ring_sum(void);

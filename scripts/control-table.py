import sys
import json, statistics as st, collections
import re
rows=[json.loads(re.sub(r"\"wall\":\.", "\"wall\":0.", l)) for l in open(sys.argv[1])]
g=collections.defaultdict(list)
ref=collections.defaultdict(list)
for r in rows:
    g[(r['env'],r['n'],r['method'])].append(r)
    ref[r['env']].append(r)
def ms(x):
    if len(x)==1: return f"{x[0]:.2f}"
    return f"{st.mean(x):.2f} ± {st.stdev(x):.2f}"
print("| env | episodes | method | seeds | return (mean ± sd over seeds) | normalised | test top-1 | IRL iterations | wall s |")
print("|---|---|---|---|---|---|---|---|---|")
for env in ['CartPole-v0','MountainCar-v0','Acrobot-v1']:
    ex=[r['eval']['expert_return'] for r in ref[env]]; ra=[r['eval']['random_return'] for r in ref[env]]
    if ex: print(f"| {env} | – | expert | – | {st.mean(ex):.2f} | 1 | – | – | – |\n| {env} | – | random | – | {st.mean(ra):.2f} | 0 | – | – | – |")
    for n in [1,10,100]:
        for m in ['bc','tril','tril+dsfn']:
            x=g.get((env,n,m))
            if not x: continue
            R=[r['eval']['mean_return'] for r in x]; N=[r['eval']['normalized_return'] for r in x]
            T=[r['eval']['test_top1'] for r in x if r['eval'].get('test_top1') is not None]; W=[r['wall'] for r in x]
            I=[r['iterations'] for r in x if r.get('iterations') is not None]
            it=f"{st.mean(I):.1f}" if I else "–"
            print(f"| {env} | {n} | {m} | {len(x)} | {ms(R)} | {ms(N)} | {ms(T) if T else 'n/a'} | {it} | {st.mean(W):.1f} |")

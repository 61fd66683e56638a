from glob import glob

from setuptools import find_packages, setup

package_name = 'whip_optimizer'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/atlas', glob('atlas/*.npz')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Whip project maintainers',
    maintainer_email='maintainers@whip-project.org',
    description=(
        'The search of whip-strike movements (DIRECT-L on L*): targets, objective, '
        'episode runners in-process and over the nodes, worker pools, and the optimiser '
        'node.'
    ),
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'optimiser_node = whip_optimizer.optimiser_node:main',
        ],
    },
)
